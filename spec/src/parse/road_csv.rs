//! Measured road profiles: a CSV of `time, zr` samples (s, m).
//!
//! Format: one `time, zr` pair per line, comma-separated; an optional header
//! line (any non-numeric first line of two fields); blank lines and lines
//! starting with `#` are skipped. At least two samples, all finite, time
//! strictly increasing.

use std::path::{Path, PathBuf};

use super::cx::Cx;
use super::value::{Item, Table};
use crate::model::Road;

/// Largest road CSV accepted, in bytes (16 MiB).
pub const MAX_CSV_BYTES: u64 = 16 * 1024 * 1024;
/// CSV problems reported per file before the rest are summarized.
const MAX_REPORTED: usize = 5;

/// What a CSV holds, for messages.
pub(crate) struct CsvKind {
    /// e.g. `road CSV`.
    pub what: &'static str,
    /// e.g. `time, zr (s, m)`.
    pub columns: &'static str,
}

/// A road profile: `time, zr`.
pub(crate) const ROAD: CsvKind = CsvKind {
    what: "road CSV",
    columns: "time, zr (s, m)",
};

/// A disturbance signal: `time, w`.
pub(crate) const SIGNAL: CsvKind = CsvKind {
    what: "disturbance CSV",
    columns: "time, w (s, the disturbance's unit)",
};

/// A reference signal: `time, r`.
pub(crate) const SETPOINT: CsvKind = CsvKind {
    what: "set-point CSV",
    columns: "time, r (s, the output's unit)",
};

/// Reads `file = "…"` and the road profile it names.
pub(crate) fn parse(cx: &mut Cx, table: &Table, base_dir: Option<&Path>) -> Option<Road> {
    let (path, samples) = parse_samples(cx, table, base_dir, &ROAD)?;
    Some(Road::Csv { path, samples })
}

/// Reads `file = "…"`: the path as written and the samples of the file.
pub(crate) fn parse_samples(
    cx: &mut Cx,
    table: &Table,
    base_dir: Option<&Path>,
    kind: &CsvKind,
) -> Option<(String, Vec<(f64, f64)>)> {
    let item = table.require(
        cx,
        "file",
        &format!("the path of a CSV with columns {}", kind.columns),
    )?;
    let written = item.str(cx)?;
    if !super::names::check_text(cx, written, item.span(), &item.key, 1024) {
        return None;
    }
    let path = resolve(cx, &item, written, base_dir, kind.what)?;
    let text = match read(&path) {
        Ok(text) => text,
        Err(problem) => {
            let d = cx
                .at(
                    item.span(),
                    &item.key,
                    format!("cannot read {} `{written}`: {problem}", kind.what),
                )
                .hint("paths are relative to the directory of the spec file");
            cx.emit(d);
            return None;
        }
    };
    match samples(&text) {
        Ok(samples) => Some((written.to_string(), samples)),
        Err(problems) => {
            report(cx, &item, written, &problems, kind);
            None
        }
    }
}

/// The file's location: absolute, or under `base_dir`.
fn resolve(
    cx: &mut Cx,
    item: &Item,
    written: &str,
    base_dir: Option<&Path>,
    what: &str,
) -> Option<PathBuf> {
    let path = Path::new(written);
    if path.is_absolute() {
        return Some(path.to_path_buf());
    }
    match base_dir {
        Some(dir) => Some(dir.join(path)),
        None => {
            let d = cx
                .at(item.span(), &item.key, format!("relative {what} path `{written}` but no base directory"))
                .hint("load the spec from a file (`spec::load`), pass a base directory, or use an absolute path");
            cx.emit(d);
            None
        }
    }
}

/// The file's text, refusing FIFOs, devices, huge or non-UTF-8 files.
fn read(path: &Path) -> Result<String, String> {
    let bytes = crate::source::read_regular_file(path, MAX_CSV_BYTES).map_err(|e| match e {
        crate::source::ReadError::TooLarge(_) => {
            format!("larger than {} MiB", MAX_CSV_BYTES / (1024 * 1024))
        }
        other => other.to_string(),
    })?;
    String::from_utf8(bytes).map_err(|e| format!("not UTF-8 text ({e})"))
}

/// One problem, with its 1-based CSV line (0 for whole-file problems).
pub(crate) type Problem = (usize, String);

/// Parses the samples; all problems found, if any.
pub(crate) fn samples(text: &str) -> Result<Vec<(f64, f64)>, Vec<Problem>> {
    let mut out: Vec<(f64, f64)> = Vec::new();
    let mut problems = Vec::new();
    let mut seen_line = false;
    for (i, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let first = !seen_line;
        seen_line = true;
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        if fields.len() != 2 {
            problems.push((
                i + 1,
                format!("{} fields, expected 2 (time, value)", fields.len()),
            ));
            continue;
        }
        let (t, z) = (fields[0].parse::<f64>(), fields[1].parse::<f64>());
        let (t, z) = match (t, z) {
            (Ok(t), Ok(z)) => (t, z),
            _ if first => continue, // a header line
            _ => {
                problems.push((i + 1, format!("`{line}` is not two numbers")));
                continue;
            }
        };
        if !(t.is_finite() && z.is_finite()) {
            problems.push((i + 1, "values must be finite".to_string()));
            continue;
        }
        if let Some(&(prev, _)) = out.last()
            && t <= prev
        {
            problems.push((
                i + 1,
                format!("time {t} is not after the previous time {prev}"),
            ));
            continue;
        }
        out.push((t, z));
    }
    if problems.is_empty() && out.len() < 2 {
        problems.push((0, format!("{} samples, need at least 2", out.len())));
    }
    if problems.is_empty() {
        Ok(out)
    } else {
        Err(problems)
    }
}

/// One diagnostic per problem (a few), located at the `file` value.
fn report(cx: &mut Cx, item: &Item, written: &str, problems: &[Problem], kind: &CsvKind) {
    let what = kind.what;
    for (line, problem) in problems.iter().take(MAX_REPORTED) {
        let message = match line {
            0 => format!("{what} `{written}`: {problem}"),
            n => format!("{what} `{written}`, line {n}: {problem}"),
        };
        let d = cx.at(item.span(), &item.key, message).expected(format!(
            "lines `{}`, time strictly increasing, at least 2 samples",
            kind.columns
        ));
        cx.emit(d);
    }
    if problems.len() > MAX_REPORTED {
        let more = problems.len() - MAX_REPORTED;
        cx.error(
            item.span(),
            &item.key,
            format!("{what} `{written}`: {more} more problems"),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::samples;

    #[test]
    fn header_comments_and_blank_lines() {
        let text = "# measured\ntime, zr\n0.0, 0.0\n\n0.5, 0.01\n1.0,0.02\n";
        assert_eq!(
            samples(text),
            Ok(vec![(0.0, 0.0), (0.5, 0.01), (1.0, 0.02)])
        );
        assert_eq!(samples("0,0\n1,1"), Ok(vec![(0.0, 0.0), (1.0, 1.0)]));
    }

    #[test]
    fn bad_files_name_their_lines() {
        let lines =
            |text: &str| -> Vec<usize> { samples(text).unwrap_err().iter().map(|p| p.0).collect() };
        assert_eq!(lines("t,z\n0,0\n0,1\n"), [3]);
        assert_eq!(lines("0,0\n1,x\n2,inf\n3\n"), [2, 3, 4]);
        assert_eq!(lines("t,z\n0,0\n"), [0]);
        assert_eq!(lines(""), [0]);
    }
}
