//! VTK XML output that ParaView opens: cell data on an ImageData grid (`.vti`, raw appended
//! binary, little-endian, UInt64 headers) and `.pvd` collections indexing files by time.

/// One cell-data array: a name, its number of components and the values (x fastest,
/// components interleaved).
pub struct CellArray<'a> {
    pub name: &'a str,
    pub components: usize,
    pub values: Vec<f64>,
}

/// Encode an ImageData file with `cells` cells of size `spacing` (m) starting at the origin.
pub fn encode_image(cells: [usize; 3], spacing: [f64; 3], arrays: &[CellArray]) -> Vec<u8> {
    let extent = format!("0 {} 0 {} 0 {}", cells[0], cells[1], cells[2]);
    let mut xml = String::new();
    xml.push_str("<?xml version=\"1.0\"?>\n");
    xml.push_str(
        "<VTKFile type=\"ImageData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n",
    );
    xml.push_str(&format!(
        "<ImageData WholeExtent=\"{extent}\" Origin=\"0 0 0\" Spacing=\"{} {} {}\">\n",
        spacing[0], spacing[1], spacing[2]
    ));
    xml.push_str(&format!("<Piece Extent=\"{extent}\">\n<CellData>\n"));
    let mut offset = 0usize;
    for array in arrays {
        xml.push_str(&format!(
            "<DataArray type=\"Float64\" Name=\"{}\" NumberOfComponents=\"{}\" format=\"appended\" offset=\"{offset}\"/>\n",
            array.name, array.components
        ));
        offset += 8 + array.values.len() * 8;
    }
    xml.push_str("</CellData>\n</Piece>\n</ImageData>\n<AppendedData encoding=\"raw\">\n_");
    let mut out = xml.into_bytes();
    for array in arrays {
        out.extend_from_slice(&((array.values.len() * 8) as u64).to_le_bytes());
        for value in &array.values {
            out.extend_from_slice(&value.to_le_bytes());
        }
    }
    out.extend_from_slice(b"\n</AppendedData>\n</VTKFile>\n");
    out
}

/// Encode a `.pvd` collection of (time, file name) entries.
pub fn encode_collection(entries: &[(f64, String)]) -> Vec<u8> {
    let mut xml = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n<Collection>\n",
    );
    for (time, file) in entries {
        xml.push_str(&format!(
            "<DataSet timestep=\"{time}\" group=\"\" part=\"0\" file=\"{file}\"/>\n"
        ));
    }
    xml.push_str("</Collection>\n</VTKFile>\n");
    xml.into_bytes()
}

/// One point-data array of a particle file: Float64 values (`components` per point) or Int64.
pub enum PointArray<'a> {
    Float {
        name: &'a str,
        components: usize,
        values: Vec<f64>,
    },
    Integer {
        name: &'a str,
        values: Vec<i64>,
    },
}

/// Encode particles as a VTK UnstructuredGrid of vertices (`.vtu`, raw appended binary).
pub fn encode_particles(points: &[[f64; 3]], arrays: &[PointArray]) -> Vec<u8> {
    let count = points.len();
    let mut xml = String::new();
    xml.push_str("<?xml version=\"1.0\"?>\n");
    xml.push_str(
        "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n",
    );
    xml.push_str(&format!(
        "<UnstructuredGrid>\n<Piece NumberOfPoints=\"{count}\" NumberOfCells=\"{count}\">\n<PointData>\n"
    ));
    let mut blocks: Vec<Vec<u8>> = Vec::new();
    let mut offset = 0usize;
    let mut declare = |xml: &mut String, header: String, bytes: Vec<u8>| {
        xml.push_str(&header.replace("OFFSET", &offset.to_string()));
        offset += 8 + bytes.len();
        blocks.push(bytes);
    };
    for array in arrays {
        match array {
            PointArray::Float {
                name,
                components,
                values,
            } => declare(
                &mut xml,
                format!(
                    "<DataArray type=\"Float64\" Name=\"{name}\" NumberOfComponents=\"{components}\" format=\"appended\" offset=\"OFFSET\"/>\n"
                ),
                values.iter().flat_map(|v| v.to_le_bytes()).collect(),
            ),
            PointArray::Integer { name, values } => declare(
                &mut xml,
                format!(
                    "<DataArray type=\"Int64\" Name=\"{name}\" format=\"appended\" offset=\"OFFSET\"/>\n"
                ),
                values.iter().flat_map(|v| v.to_le_bytes()).collect(),
            ),
        }
    }
    xml.push_str("</PointData>\n<Points>\n");
    declare(
        &mut xml,
        "<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"appended\" offset=\"OFFSET\"/>\n".into(),
        points.iter().flatten().flat_map(|v| v.to_le_bytes()).collect(),
    );
    xml.push_str("</Points>\n<Cells>\n");
    declare(
        &mut xml,
        "<DataArray type=\"Int64\" Name=\"connectivity\" format=\"appended\" offset=\"OFFSET\"/>\n"
            .into(),
        (0..count as i64).flat_map(|v| v.to_le_bytes()).collect(),
    );
    declare(
        &mut xml,
        "<DataArray type=\"Int64\" Name=\"offsets\" format=\"appended\" offset=\"OFFSET\"/>\n"
            .into(),
        (1..=count as i64).flat_map(|v| v.to_le_bytes()).collect(),
    );
    // VTK_VERTEX = 1.
    declare(
        &mut xml,
        "<DataArray type=\"UInt8\" Name=\"types\" format=\"appended\" offset=\"OFFSET\"/>\n".into(),
        vec![1u8; count],
    );
    xml.push_str("</Cells>\n</Piece>\n</UnstructuredGrid>\n<AppendedData encoding=\"raw\">\n_");
    let mut out = xml.into_bytes();
    for block in blocks {
        out.extend_from_slice(&(block.len() as u64).to_le_bytes());
        out.extend_from_slice(&block);
    }
    out.extend_from_slice(b"\n</AppendedData>\n</VTKFile>\n");
    out
}
