//! `load`: I/O errors, size and encoding limits, CSV roads resolved and checked.

mod common;

use std::path::{Path, PathBuf};

use common::{VEHICLE, edit, position};
use spec::{Road, load};

/// A fresh directory under the target's temp dir.
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("spec-files")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("roads")).unwrap();
    dir
}

/// The paper spec with its bump scenario replaced by a CSV road (and without the paper
/// comparison, which only a bump road may ask for).
fn with_csv_road(file: &str) -> String {
    edit(
        VEHICLE,
        &[
            (
                "road = \"bump\"\nheight = 0.07                  # m\nlength = 0.8                   # m\nspeed_kmh = 20.0\nstart = 0.5                    # our choice: s of flat road before the bump\n",
                &format!("road = \"csv\"\nfile = \"{file}\"\n"),
            ),
            (
                "compare = \"liu2024.table9\"     # print the paper's Table 9 beside ours\n",
                "",
            ),
        ],
    )
}

/// Distinct files, distinct names, each safe to show: a newline, a bidi control, a tab, an
/// escape, a backslash and bytes that are not UTF-8 are written escaped, and no file name can
/// spell another's escape. (Unix: no Windows file system takes such names.)
#[cfg(unix)]
#[test]
fn source_names_are_escaped_and_distinct() {
    let dir = scratch("names");
    let mut files: Vec<std::ffi::OsString> = [
        "a\nb.toml",
        "a\\u{a}b.toml",
        "a\u{202e}b.toml",
        "a\\u{202e}b.toml",
        "a\tb\u{1b}[2J.toml",
        "a\\b.toml",
        "a\\\\b.toml",
        "a\u{fffd}.toml",
        "a\\xff.toml",
    ]
    .iter()
    .map(Into::into)
    .collect();
    #[cfg(unix)]
    {
        use std::os::unix::ffi::OsStrExt;
        files.push(std::ffi::OsStr::from_bytes(b"a\xff.toml").to_owned());
        files.push(std::ffi::OsStr::from_bytes(b"a\xfe.toml").to_owned());
    }
    let mut names = Vec::new();
    for file in &files {
        let path = dir.join(file);
        std::fs::write(&path, "").unwrap();
        let name = spec::source_name(&path);
        assert!(!name.chars().any(spec::text::is_unsafe), "{name:?}");
        assert_eq!(spec::text::escape(&name), name);
        let stem = name.rsplit('/').next().unwrap().to_string();
        assert!(
            !names.contains(&stem),
            "{file:?} and another file are both `{stem}`"
        );
        names.push(stem);
    }
    assert!(names.contains(&"a\\u{a}b.toml".to_string()), "{names:?}");
    assert!(names.contains(&"a\\\\b.toml".to_string()), "{names:?}");
    #[cfg(unix)]
    assert!(names.contains(&"a\\xff.toml".to_string()), "{names:?}");
}

#[test]
fn missing_file_is_an_error_at_1_1() {
    let path = scratch("missing").join("nope.toml");
    let diags = load(&path).unwrap_err();
    assert_eq!(diags.len(), 1);
    let d = &diags.0[0];
    assert_eq!((d.line, d.column), (1, 1));
    assert!(d.message.contains("cannot read"), "{d}");
    // Named relative to the workspace root (the file name alone outside it).
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    let expected = match path.strip_prefix(root) {
        Ok(relative) => relative.to_string_lossy().replace('\\', "/"),
        Err(_) => "nope.toml".to_string(),
    };
    assert_eq!(d.file, expected);
}

#[test]
fn files_over_1_mib_are_refused() {
    let path = scratch("large").join("big.toml");
    let padding = "#".repeat(spec::MAX_SPEC_BYTES) + "\n";
    std::fs::write(&path, padding + VEHICLE).unwrap();
    let diags = load(&path).unwrap_err();
    assert_eq!(diags.len(), 1);
    assert!(diags.0[0].message.contains("1 MiB"), "{diags}");
    // parse_str applies the same limit.
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(
        spec::parse_str(&text, "big.toml", None).unwrap_err().0[0]
            .message
            .contains("1 MiB")
    );
}

#[test]
fn non_utf8_is_located_at_the_bad_byte() {
    let path = scratch("latin1").join("latin1.toml");
    let mut bytes = b"name = \"vehicle\"\ndescription = \"caf".to_vec();
    bytes.push(0xE9); // é in Latin-1
    bytes.extend_from_slice(b"\"\n");
    std::fs::write(&path, bytes).unwrap();
    let d = &load(&path).unwrap_err().0[0];
    assert_eq!((d.line, d.column), (2, 19));
    assert!(d.message.contains("UTF-8"), "{d}");
}

#[test]
fn csv_road_is_read_relative_to_the_spec() {
    let dir = scratch("good");
    std::fs::write(dir.join("roads/r.csv"), "time,zr\n0,0\n0.5,0.01\n1.0,0\n").unwrap();
    std::fs::write(dir.join("s.toml"), with_csv_road("roads/r.csv")).unwrap();
    let spec = load(&dir.join("s.toml")).unwrap_or_else(|d| panic!("{d}"));
    match &spec.simulation.scenarios[0].road {
        Road::Csv { path, samples } => {
            assert_eq!(path, "roads/r.csv");
            assert_eq!(samples, &[(0.0, 0.0), (0.5, 0.01), (1.0, 0.0)]);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn bad_csv_errors_are_at_the_file_key_and_name_the_csv_line() {
    let dir = scratch("bad");
    std::fs::write(
        dir.join("roads/r.csv"),
        "time,zr\n0,0\n0.5,0.01\n0.5,0.02\n1.0,nan\n",
    )
    .unwrap();
    let src = with_csv_road("roads/r.csv");
    std::fs::write(dir.join("s.toml"), &src).unwrap();
    let diags = load(&dir.join("s.toml")).unwrap_err();
    assert_eq!(diags.len(), 2, "{diags}");
    for d in diags.iter() {
        assert_eq!(d.key, "simulation.scenario[0].file");
        assert_eq!(
            (d.line, d.column),
            position(&src, "file = ⟪\"roads/r.csv\"")
        );
    }
    assert!(
        diags.0[0].message.contains("line 4: time 0.5 is not after"),
        "{diags}"
    );
    assert!(
        diags.0[1].message.contains("line 5: values must be finite"),
        "{diags}"
    );
}

#[test]
fn csv_needs_two_samples_and_an_existing_file() {
    let dir = scratch("short");
    std::fs::write(dir.join("roads/one.csv"), "0,0\n").unwrap();
    std::fs::write(dir.join("s.toml"), with_csv_road("roads/one.csv")).unwrap();
    let d = &load(&dir.join("s.toml")).unwrap_err().0[0];
    assert!(d.message.contains("1 samples, need at least 2"), "{d}");

    std::fs::write(dir.join("s.toml"), with_csv_road("roads/absent.csv")).unwrap();
    let d = &load(&dir.join("s.toml")).unwrap_err().0[0];
    assert!(d.message.contains("cannot read road CSV"), "{d}");
}

#[test]
fn relative_csv_without_base_dir_is_an_error() {
    let src = with_csv_road("roads/r.csv");
    let diags = spec::parse_str(&src, "test.toml", None).unwrap_err();
    assert_eq!(diags.len(), 1);
    let d = &diags.0[0];
    assert_eq!(
        (d.line, d.column),
        position(&src, "file = ⟪\"roads/r.csv\"")
    );
    assert!(d.message.contains("no base directory"), "{d}");
}

#[test]
fn absolute_csv_works_without_base_dir() {
    let dir = scratch("absolute");
    let csv = dir.join("roads/r.csv");
    std::fs::write(&csv, "0,0\n1,0.01\n").unwrap();
    let src = with_csv_road(&csv.display().to_string().replace('\\', "\\\\"));
    let spec = spec::parse_str(&src, "test.toml", None).unwrap_or_else(|d| panic!("{d}"));
    assert!(
        matches!(&spec.simulation.scenarios[0].road, Road::Csv { samples, .. } if samples.len() == 2)
    );
}
