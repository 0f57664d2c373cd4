//! File helpers for `synth build`: write only changed bytes, register a module in
//! `generated/src/lib.rs`.

use std::io;
use std::path::Path;

/// Write `contents` to `path` unless the file already holds exactly these bytes; returns
/// whether it wrote (so unchanged generated files keep their timestamps and builds stay
/// incremental).
pub fn write_if_changed(path: impl AsRef<Path>, contents: &str) -> io::Result<bool> {
    let path = path.as_ref();
    match std::fs::read(path) {
        Ok(existing) if existing == contents.as_bytes() => Ok(false),
        Ok(_) => std::fs::write(path, contents).map(|()| true),
        Err(e) if e.kind() == io::ErrorKind::NotFound => {
            std::fs::write(path, contents).map(|()| true)
        }
        Err(e) => Err(e),
    }
}

/// The attribute that keeps rustfmt away from a generated module file: its
/// bytes are prettyplease's, and `cargo fmt` must not make it stale.
const SKIP: &str = "#[rustfmt::skip] ";

/// `lib_rs` with `#[rustfmt::skip] pub mod <module>;` added: the `pub mod` lines stay one
/// sorted block after the header (docs and inner attributes); nothing changes if the module
/// is already listed.
pub fn register_module(lib_rs: &str, module: &str) -> String {
    let line = format!("{SKIP}pub mod {module};");
    let lines: Vec<&str> = lib_rs.lines().collect();
    if lines.iter().any(|l| l.trim() == line) {
        return lib_rs.to_string();
    }
    let bare = |l: &str| {
        l.trim()
            .trim_start_matches(SKIP.trim_end())
            .trim()
            .to_string()
    };
    let is_mod = |l: &str| {
        let t = bare(l);
        t.starts_with("pub mod ") && t.ends_with(';')
    };
    let mut mods: Vec<String> = lines
        .iter()
        .filter(|l| is_mod(l))
        .map(|l| format!("{SKIP}{}", bare(l)))
        .collect();
    mods.push(line);
    mods.sort();
    let mut out = Vec::new();
    let mut placed = false;
    for l in &lines {
        if is_mod(l) {
            if !placed {
                out.extend(mods.iter().cloned());
                placed = true;
            }
        } else {
            out.push(l.to_string());
        }
    }
    if !placed {
        while out.last().is_some_and(|l| l.trim().is_empty()) {
            out.pop();
        }
        if !out.is_empty() {
            out.push(String::new());
        }
        out.extend(mods);
    }
    let mut text = out.join("\n");
    text.push('\n');
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEADER: &str = "//! Generated controllers.\n#![cfg_attr(not(test), no_std)]\n#![deny(missing_docs, warnings)]\n";

    #[test]
    fn registers_into_an_empty_list() {
        let out = register_module(HEADER, "vehicle");
        assert!(out.starts_with(HEADER), "{out}");
        assert!(
            out.ends_with("\n#[rustfmt::skip] pub mod vehicle;\n"),
            "{out}"
        );
    }

    #[test]
    fn keeps_the_list_sorted_and_the_header() {
        let lib = format!("{HEADER}\npub mod alpha;\n#[rustfmt::skip] pub mod zulu;\n");
        let out = register_module(&lib, "mike");
        assert_eq!(
            out,
            format!(
                "{HEADER}\n#[rustfmt::skip] pub mod alpha;\n#[rustfmt::skip] pub mod mike;\n\
                 #[rustfmt::skip] pub mod zulu;\n"
            )
        );
        // Idempotent.
        assert_eq!(register_module(&out, "mike"), out);
        assert_eq!(register_module(&out, "alpha"), out);
    }

    #[test]
    fn writes_only_when_changed() {
        let dir = std::env::temp_dir().join(format!("codegen-wic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("out.rs");
        let _ = std::fs::remove_file(&path);
        assert!(write_if_changed(&path, "a").unwrap());
        assert!(!write_if_changed(&path, "a").unwrap());
        assert!(write_if_changed(&path, "b").unwrap());
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "b");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
