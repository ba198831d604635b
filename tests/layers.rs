//! The rooms of the library and their order (docs/developer-guide.md, "The rooms and their
//! order"): every `crate::ROOM` path in the code of a room (comments left out) names a room
//! listed before it in that order, or itself. A new arrow up fails here with the file and the
//! line.

use std::path::{Path, PathBuf};

/// The order of the rooms, lowest first, as the developer guide writes it.
fn order() -> Vec<String> {
    let guide = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/developer-guide.md"),
    )
    .expect("docs/developer-guide.md is readable");
    let section = guide
        .split("### The rooms and their order")
        .nth(1)
        .expect("the developer guide has the section on the rooms' order");
    let line = section
        .lines()
        .find(|line| line.starts_with("    ") && line.contains(','))
        .expect("the section lists the rooms, indented, separated by commas");
    line.split(',')
        .map(|room| room.trim().to_string())
        .collect()
}

/// Every `.rs` file under `directory`.
fn sources(directory: &Path, found: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(directory).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            sources(&path, found);
        } else if path.extension().is_some_and(|e| e == "rs") {
            found.push(path);
        }
    }
}

/// The room of a file given by its path under src/: its folder, or its own name for a
/// top-level file.
fn room_of(relative: &Path) -> String {
    let first = relative.components().next().unwrap();
    let name = first.as_os_str().to_string_lossy();
    name.trim_end_matches(".rs").to_string()
}

/// The rooms that a line of code names through `crate::`.
fn named_rooms(line: &str) -> Vec<String> {
    let code = line.split("//").next().unwrap();
    code.match_indices("crate::")
        .filter_map(|(at, _)| {
            let rest = &code[at + "crate::".len()..];
            let name: String = rest
                .chars()
                .take_while(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || *c == '_')
                .collect();
            (!name.is_empty()).then_some(name)
        })
        .collect()
}

#[test]
fn every_arrow_between_the_rooms_points_down() {
    let order = order();
    let rank = |room: &str| order.iter().position(|r| r == room);
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    sources(&src, &mut files);
    // The program on top of the library, src/bin/sheetflow/ (the command line, its commands,
    // the validation harness and the benchmarks), and the library's root, lib.rs.
    let program = ["bin", "lib"];
    let mut upward = Vec::new();
    let mut rooms_seen = std::collections::BTreeSet::new();
    for file in &files {
        let relative = file.strip_prefix(&src).unwrap();
        let room = room_of(relative);
        if program.contains(&room.as_str()) {
            continue;
        }
        rooms_seen.insert(room.clone());
        let own = rank(&room).unwrap_or_else(|| {
            panic!(
                "{} is in the room `{room}`, which the developer guide's order does not list",
                relative.display()
            )
        });
        let text = std::fs::read_to_string(file).unwrap();
        for (number, line) in text.lines().enumerate() {
            if line.trim_start().starts_with("//") {
                continue;
            }
            for target in named_rooms(line) {
                match rank(&target) {
                    Some(other) if other <= own => {}
                    Some(_) => upward.push(format!(
                        "src/{}:{}: `{room}` uses `{target}`, a room above it",
                        relative.display(),
                        number + 1
                    )),
                    None => {}
                }
            }
        }
    }
    assert!(
        rooms_seen.len() >= 10,
        "only {} rooms found: {rooms_seen:?}",
        rooms_seen.len()
    );
    assert!(
        upward.is_empty(),
        "arrows that point up:\n{}",
        upward.join("\n")
    );
}

/// The check itself: a path into a higher room is found, one in a comment is not.
#[test]
fn the_check_finds_a_path_in_code_and_not_in_a_comment() {
    assert_eq!(
        named_rooms("use crate::coupling::Coupling;"),
        vec!["coupling"]
    );
    assert_eq!(
        named_rooms("let x = crate::fluid::column::profile(f, g); // crate::simulation"),
        vec!["fluid"]
    );
    assert!(named_rooms("    /// see `crate::simulation`").is_empty());
    assert!(named_rooms("crate::PROGRAM").is_empty());
}
