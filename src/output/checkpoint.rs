//! Checkpoint files: the whole state of a run, to continue it later (`sheetflow run CASE
//! --restart DIR`). `DIR/checkpoint/state.bin` is the latest checkpoint; the one before it stays
//! as `state.previous.bin` until the new one is complete on disk, so a crash while writing never
//! leaves the run without a usable checkpoint.
//!
//! Layout (little endian):
//!
//! ```text
//! bytes 0..16   magic "SHEETFLOW-CKPT\0\0"
//! bytes 16..20  format version (u32), FORMAT_VERSION
//! bytes 20..28  payload length (u64)
//! bytes 28..36  FNV-1a 64 checksum of the payload (u64)
//! bytes 36..    payload: the state, bincode (fixed-width integers, little endian)
//! ```
//!
//! The version changes whenever the state's layout changes; a file of another version is refused
//! with both versions named, never misread.
//!
//! Random numbers are drawn only while a case builds its bed (`particles.seed`), never during a
//! run, so a checkpoint has no generator state to keep.

use std::path::{Path, PathBuf};

use bincode::Options;
use serde::Serialize;
use serde::de::DeserializeOwned;

use super::write_atomic;

/// Version of the checkpoint layout written by this program: 2 since the neighbour list no
/// longer stores its cross-chunk loads (they are derived from the list); 8 since each contact's
/// history holds its dashpot's factor; 9 since each output writer saves its own state (the
/// writers as plug-ins, `simulation/writers/`); 10 since each grain carries whether it is held
/// (fixed or asleep) and the model its grains' sleep (`particles.sleep`); 11 since the output
/// writers are saved as one list, each under its registered name; 12 since `profiles.nc` and
/// `phase_averages.nc` carry the turbulence's profiles (`nu_t`, and `k` and `epsilon` under
/// k–ε), of which a writer saved under 11 holds no rows.
pub const FORMAT_VERSION: u32 = 12;

const MAGIC: &[u8; 16] = b"SHEETFLOW-CKPT\0\0";
const HEADER_LEN: usize = 36;

/// The checkpoint folder of an output directory.
pub fn folder(directory: &Path) -> PathBuf {
    directory.join("checkpoint")
}

/// The latest checkpoint file of an output directory.
pub fn latest(directory: &Path) -> PathBuf {
    folder(directory).join("state.bin")
}

/// The previous checkpoint file, kept while a new one is written.
pub fn previous(directory: &Path) -> PathBuf {
    folder(directory).join("state.previous.bin")
}

fn options() -> impl Options {
    bincode::DefaultOptions::new()
        .with_fixint_encoding()
        .with_little_endian()
}

/// FNV-1a 64-bit hash.
fn checksum(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |hash, &byte| {
        (hash ^ byte as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// The file bytes of `state`.
pub fn encode<T: Serialize>(state: &T) -> Vec<u8> {
    let payload = options()
        .serialize(state)
        .expect("the simulation state serialises (plain data)");
    frame(&payload)
}

/// The file bytes of an encoded state `payload`: header (magic, version, length, checksum) and
/// the payload.
pub fn frame(payload: &[u8]) -> Vec<u8> {
    let mut bytes = Vec::with_capacity(HEADER_LEN + payload.len());
    bytes.extend_from_slice(MAGIC);
    bytes.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    bytes.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    bytes.extend_from_slice(&checksum(payload).to_le_bytes());
    bytes.extend_from_slice(payload);
    bytes
}

/// Size (bytes) of the checkpoint file of `state`, without encoding it.
pub fn encoded_len<T: Serialize>(state: &T) -> u64 {
    HEADER_LEN as u64
        + options()
            .serialized_size(state)
            .expect("the simulation state serialises (plain data)")
}

/// The payload of checkpoint file `bytes` (the part after the header).
pub fn payload(bytes: &[u8]) -> &[u8] {
    &bytes[HEADER_LEN.min(bytes.len())..]
}

/// The state in `bytes` (a checkpoint file's contents); `name` labels the messages.
pub fn decode<T: DeserializeOwned>(bytes: &[u8], name: &str) -> Result<T, String> {
    if bytes.len() < HEADER_LEN || &bytes[..16] != MAGIC {
        return Err(format!("{name} is not a sheetflow checkpoint"));
    }
    let word = |range: std::ops::Range<usize>| {
        let mut value = [0u8; 8];
        value[..range.len()].copy_from_slice(&bytes[range]);
        u64::from_le_bytes(value)
    };
    let version = word(16..20) as u32;
    if version != FORMAT_VERSION {
        return Err(format!(
            "{name} has checkpoint format version {version}; this sheetflow ({}) reads version \
             {FORMAT_VERSION} only: continue the run with the program version that wrote it",
            env!("CARGO_PKG_VERSION")
        ));
    }
    let length = word(20..28);
    let payload = &bytes[HEADER_LEN..];
    if payload.len() as u64 != length {
        return Err(format!(
            "{name} is truncated or padded: {} payload bytes, the header says {length}",
            payload.len()
        ));
    }
    if checksum(payload) != word(28..36) {
        return Err(format!("{name} is corrupt: its checksum does not match"));
    }
    options()
        .with_limit(length)
        .deserialize(payload)
        .map_err(|error| format!("{name} does not hold a state this program can read: {error}"))
}

/// Write `bytes` as the latest checkpoint of `directory`, keeping the previous one until the new
/// one is complete.
pub fn write(directory: &Path, bytes: &[u8]) -> std::io::Result<()> {
    std::fs::create_dir_all(folder(directory))?;
    let staged = staged(directory);
    write_atomic(&staged, bytes)?;
    let latest = latest(directory);
    if latest.exists() {
        std::fs::rename(&latest, previous(directory))?;
    }
    std::fs::rename(&staged, &latest)?;
    super::sync_directory(&latest)
}

/// The complete new checkpoint, before [`write`] renames it to the latest.
fn staged(directory: &Path) -> PathBuf {
    folder(directory).join("state.new.bin")
}

/// The checkpoint files of `directory`, newest first: a complete new one whose renames a kill
/// cut short (it exists only then), the latest, the previous.
pub fn candidates(directory: &Path) -> [PathBuf; 3] {
    [staged(directory), latest(directory), previous(directory)]
}

/// Read the latest checkpoint of `directory` (or the previous one, if the latest is missing
/// because a write was cut short).
pub fn read(directory: &Path) -> Result<Vec<u8>, String> {
    let latest = latest(directory);
    let path = if latest.exists() {
        latest
    } else {
        previous(directory)
    };
    std::fs::read(&path).map_err(|error| {
        format!(
            "cannot read the checkpoint {}: {error} (a run writes one at its end, on SIGINT or \
             SIGTERM, when it stops on an instability, and every output.checkpoint_every)",
            path.display()
        )
    })
}

/// The newest checkpoint of `directory` that decodes ([`candidates`]): its state, its file, and
/// a line for each newer file passed over (damaged, or of another version). An error names
/// every file tried and why it failed, or the missing folder.
pub fn read_newest<T: DeserializeOwned>(
    directory: &Path,
) -> Result<(T, PathBuf, Vec<String>), String> {
    let folder = folder(directory);
    if !folder.is_dir() {
        return Err(format!(
            "{} holds no checkpoint: the folder {} does not exist (a run writes one at its end, \
             on SIGINT or SIGTERM, when it stops on an instability, every \
             output.checkpoint_every and every output.checkpoint_wall_minutes)",
            directory.display(),
            folder.display()
        ));
    }
    let mut passed_over = Vec::new();
    for path in candidates(directory) {
        let bytes = match std::fs::read(&path) {
            Ok(bytes) => bytes,
            Err(error) if error.kind() == std::io::ErrorKind::NotFound => continue,
            Err(error) => {
                passed_over.push(format!("cannot read {}: {error}", path.display()));
                continue;
            }
        };
        match decode(&bytes, &path.display().to_string()) {
            Ok(state) => return Ok((state, path, passed_over)),
            Err(error) => passed_over.push(error),
        }
    }
    if passed_over.is_empty() {
        return Err(format!(
            "{} holds no checkpoint file (state.bin or state.previous.bin)",
            folder.display()
        ));
    }
    Err(format!(
        "no checkpoint in {} can be read: {}",
        folder.display(),
        passed_over.join("; ")
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Serialize, serde::Deserialize, Debug, PartialEq)]
    struct State {
        time: f64,
        values: Vec<f64>,
    }

    fn state() -> State {
        State {
            time: 0.1 + 0.2,
            values: vec![1.0 / 3.0, -0.0, f64::MIN_POSITIVE, 1e300],
        }
    }

    #[test]
    fn the_newest_checkpoint_that_decodes_is_taken_and_the_damaged_one_named() {
        let directory = std::env::temp_dir().join(format!(
            "sheetflow-checkpoint-newest-{}",
            std::process::id()
        ));
        let _ = std::fs::remove_dir_all(&directory);
        let missing = read_newest::<State>(&directory).unwrap_err();
        assert!(missing.contains("does not exist"), "{missing}");
        write(&directory, &encode(&state())).unwrap();
        let mut newer = state();
        newer.time = 2.0;
        write(&directory, &encode(&newer)).unwrap();
        let (back, path, passed) = read_newest::<State>(&directory).unwrap();
        assert_eq!(
            (back.time, path.clone(), passed.len()),
            (2.0, latest(&directory), 0)
        );
        // The latest damaged: the previous one is taken and the damage named.
        let mut bytes = std::fs::read(latest(&directory)).unwrap();
        *bytes.last_mut().unwrap() ^= 1;
        std::fs::write(latest(&directory), &bytes).unwrap();
        let (back, path, passed) = read_newest::<State>(&directory).unwrap();
        assert_eq!(back, state());
        assert_eq!(path, previous(&directory));
        assert!(passed[0].contains("state.bin is corrupt"), "{passed:?}");
        // Both damaged: refused, both named.
        std::fs::write(previous(&directory), b"junk").unwrap();
        let refused = read_newest::<State>(&directory).unwrap_err();
        assert!(
            refused.contains("state.bin is corrupt")
                && refused.contains("state.previous.bin is not a sheetflow checkpoint"),
            "{refused}"
        );
    }

    #[test]
    fn round_trip_is_bit_exact() {
        let back: State = decode(&encode(&state()), "test").unwrap();
        assert_eq!(back, state());
        assert_eq!(back.values[1].to_bits(), (-0.0f64).to_bits());
    }

    #[test]
    fn damaged_files_are_refused_with_the_reason() {
        let bytes = encode(&state());
        let message = |bytes: &[u8]| decode::<State>(bytes, "state.bin").unwrap_err();
        assert!(message(b"hello").contains("not a sheetflow checkpoint"));
        assert!(message(&bytes[..bytes.len() - 3]).contains("truncated"));
        let mut flipped = bytes.clone();
        *flipped.last_mut().unwrap() ^= 1;
        assert!(message(&flipped).contains("corrupt"));
        let mut other_version = bytes.clone();
        other_version[16] = 99;
        assert!(message(&other_version).contains("format version 99"));
    }

    #[test]
    fn the_previous_checkpoint_survives_until_the_new_one_is_complete() {
        let directory =
            std::env::temp_dir().join(format!("sheetflow-checkpoint-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&directory);
        write(&directory, b"first").unwrap();
        write(&directory, b"second").unwrap();
        assert_eq!(std::fs::read(latest(&directory)).unwrap(), b"second");
        assert_eq!(std::fs::read(previous(&directory)).unwrap(), b"first");
        // A write cut off between the two renames leaves only the previous file: read takes it.
        std::fs::remove_file(latest(&directory)).unwrap();
        assert_eq!(read(&directory).unwrap(), b"first");
        std::fs::remove_dir_all(&directory).unwrap();
    }
}
