//! A minimal NetCDF-3 classic (CDF-1) writer for plane-averaged profiles: dimensions `time`
//! and `z`, coordinate variables `time(time)` and `z(z)`, and double variables `name(time, z)`
//! with `units` and `long_name` attributes. Format: Unidata's "NetCDF Classic Format
//! Specification" (big-endian, 4-byte aligned headers). The whole file is rewritten at each output
//! (fixed-size `time` dimension), which keeps the writer simple and the file always complete.

const NC_DIMENSION: u32 = 0x0A;
const NC_VARIABLE: u32 = 0x0B;
const NC_ATTRIBUTE: u32 = 0x0C;
const NC_CHAR: u32 = 2;
const NC_DOUBLE: u32 = 6;

/// One profile variable with its metadata and one row of `z` values per output time.
pub struct ProfileVariable {
    pub name: String,
    pub units: String,
    pub long_name: String,
    pub rows: Vec<Vec<f64>>,
}

fn put_u32(out: &mut Vec<u8>, value: u32) {
    out.extend_from_slice(&value.to_be_bytes());
}

fn put_name(out: &mut Vec<u8>, name: &str) {
    put_u32(out, name.len() as u32);
    out.extend_from_slice(name.as_bytes());
    while !out.len().is_multiple_of(4) {
        out.push(0);
    }
}

fn put_text_attributes(out: &mut Vec<u8>, attributes: &[(&str, &str)]) {
    if attributes.is_empty() {
        put_u32(out, 0);
        put_u32(out, 0);
        return;
    }
    put_u32(out, NC_ATTRIBUTE);
    put_u32(out, attributes.len() as u32);
    for (name, value) in attributes {
        put_name(out, name);
        put_u32(out, NC_CHAR);
        put_name(out, value); // same layout: length, bytes, padding
    }
}

struct VariableHeader<'a> {
    name: &'a str,
    dimensions: Vec<u32>,
    attributes: Vec<(&'a str, &'a str)>,
    values: Vec<f64>,
}

/// Encode a profiles file.
pub fn encode(
    title: &str,
    times: &[f64],
    heights: &[f64],
    variables: &[ProfileVariable],
) -> Vec<u8> {
    let time = Axis {
        name: "time",
        units: "s",
        long_name: "simulated time",
        values: times,
    };
    encode_on(title, &time, heights, variables)
}

/// The first dimension of a profile file: its name, units, description and values.
pub struct Axis<'a> {
    pub name: &'a str,
    pub units: &'a str,
    pub long_name: &'a str,
    pub values: &'a [f64],
}

/// As [`encode`], with `axis` in place of time (e.g. the phase of phase-averaged profiles).
pub fn encode_on(
    title: &str,
    axis: &Axis,
    heights: &[f64],
    variables: &[ProfileVariable],
) -> Vec<u8> {
    let times = axis.values;
    let mut headers = vec![
        VariableHeader {
            name: axis.name,
            dimensions: vec![0],
            attributes: vec![("units", axis.units), ("long_name", axis.long_name)],
            values: times.to_vec(),
        },
        VariableHeader {
            name: "z",
            dimensions: vec![1],
            attributes: vec![
                ("units", "m"),
                ("long_name", "height of the cell centres above the bottom"),
            ],
            values: heights.to_vec(),
        },
    ];
    for variable in variables {
        headers.push(VariableHeader {
            name: &variable.name,
            dimensions: vec![0, 1],
            attributes: vec![
                ("units", &variable.units),
                ("long_name", &variable.long_name),
            ],
            values: variable.rows.iter().flatten().copied().collect(),
        });
    }
    let header = |offsets: &[u32]| {
        let mut out = Vec::new();
        out.extend_from_slice(b"CDF\x01");
        put_u32(&mut out, 0); // numrecs: no record dimension
        put_u32(&mut out, NC_DIMENSION);
        put_u32(&mut out, 2);
        put_name(&mut out, axis.name);
        put_u32(&mut out, times.len() as u32);
        put_name(&mut out, "z");
        put_u32(&mut out, heights.len() as u32);
        put_text_attributes(&mut out, &[("title", title), ("Conventions", "CF-1.8")]);
        put_u32(&mut out, NC_VARIABLE);
        put_u32(&mut out, headers.len() as u32);
        for (variable, offset) in headers.iter().zip(offsets) {
            put_name(&mut out, variable.name);
            put_u32(&mut out, variable.dimensions.len() as u32);
            for dimension in &variable.dimensions {
                put_u32(&mut out, *dimension);
            }
            put_text_attributes(&mut out, &variable.attributes);
            put_u32(&mut out, NC_DOUBLE);
            put_u32(&mut out, (variable.values.len() * 8) as u32);
            put_u32(&mut out, *offset);
        }
        out
    };
    // The header length does not depend on the offsets' values: measure, then write.
    let header_length = header(&vec![0; headers.len()]).len() as u32;
    let mut offsets = Vec::with_capacity(headers.len());
    let mut position = header_length;
    for variable in &headers {
        offsets.push(position);
        position += (variable.values.len() * 8) as u32;
    }
    let mut out = header(&offsets);
    for variable in &headers {
        for value in &variable.values {
            out.extend_from_slice(&value.to_be_bytes());
        }
    }
    out
}
