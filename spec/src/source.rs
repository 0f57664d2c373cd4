//! Reading input files safely and naming them the same way however they were typed.

use std::io::Read;
use std::path::{Component, Path, PathBuf};

/// Reads at most `limit` bytes of the regular file at `path`; a FIFO, a device
/// or a directory is refused before it is opened (reading a FIFO would block
/// forever), and so is a file over `limit` bytes. Symbolic links to regular
/// files are followed: an input may live anywhere the user points.
pub fn read_regular_file(path: &Path, limit: u64) -> Result<Vec<u8>, ReadError> {
    let metadata = std::fs::metadata(path).map_err(ReadError::Io)?;
    if !metadata.is_file() {
        return Err(ReadError::NotRegular(kind_of(&metadata)));
    }
    let file = std::fs::File::open(path).map_err(ReadError::Io)?;
    // The same check on what was opened, in case the path changed meanwhile.
    let opened = file.metadata().map_err(ReadError::Io)?;
    if !opened.is_file() {
        return Err(ReadError::NotRegular(kind_of(&opened)));
    }
    let mut bytes = Vec::new();
    file.take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(ReadError::Io)?;
    if bytes.len() as u64 > limit {
        return Err(ReadError::TooLarge(opened.len().max(bytes.len() as u64)));
    }
    Ok(bytes)
}

/// Why [`read_regular_file`] refused.
#[derive(Debug)]
pub enum ReadError {
    /// The OS error.
    Io(std::io::Error),
    /// Not a regular file: what it is instead.
    NotRegular(&'static str),
    /// Over the limit: the file's size in bytes.
    TooLarge(u64),
}

impl std::fmt::Display for ReadError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ReadError::Io(e) => write!(f, "{e}"),
            ReadError::NotRegular(kind) => write!(f, "it is {kind}, not a regular file"),
            ReadError::TooLarge(bytes) => write!(f, "it is {bytes} bytes, over the limit"),
        }
    }
}

fn kind_of(metadata: &std::fs::Metadata) -> &'static str {
    let kind = metadata.file_type();
    if kind.is_dir() {
        return "a directory";
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if kind.is_fifo() {
            return "a FIFO (named pipe)";
        }
        if kind.is_char_device() || kind.is_block_device() {
            return "a device";
        }
        if kind.is_socket() {
            return "a socket";
        }
    }
    "a special file"
}

/// The name a spec file goes by in diagnostics and in the `@generated` header
/// of its module: its path relative to the root of the Cargo workspace that
/// holds it (the nearest enclosing directory whose `Cargo.toml` has a
/// `[workspace]` table), or the file name alone outside any workspace;
/// `/`-separated, no `.` or `..`. Symbolic links are resolved first, so every
/// spelling of the same file (`./spec/../spec/vehicle.toml`, an absolute path,
/// another working directory) gives the same name.
///
/// The name is safe to show and fits on one comment line, and distinct files get distinct
/// names: a control, bidirectional or separator character is written as its `\u{..}` escape
/// ([`crate::text::escape`]), a byte that is not UTF-8 as `\xNN`, and a backslash as `\\`
/// (so that no file name can spell another's escape).
pub fn source_name(path: &Path) -> String {
    let resolved = std::fs::canonicalize(path).unwrap_or_else(|_| lexical_absolute(path));
    let relative = resolved
        .ancestors()
        .skip(1)
        .find(|dir| is_workspace_root(dir))
        .and_then(|root| resolved.strip_prefix(root).ok());
    let named: &Path = match relative {
        Some(relative) => relative,
        None => resolved.file_name().map_or(path, Path::new),
    };
    let mut name = String::new();
    for part in named.components().filter_map(|c| match c {
        Component::Normal(part) => Some(part),
        _ => None,
    }) {
        if !name.is_empty() {
            name.push('/');
        }
        crate::text::push_os_str(&mut name, part, true);
    }
    name
}

/// `path` made absolute against the current directory, `.` and `..` resolved
/// by name (for a path that does not exist, so cannot be canonicalized).
fn lexical_absolute(path: &Path) -> PathBuf {
    let absolute = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let mut out = PathBuf::new();
    for c in absolute.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                out.pop();
            }
            other => out.push(other),
        }
    }
    out
}

fn is_workspace_root(dir: &Path) -> bool {
    std::fs::read_to_string(dir.join("Cargo.toml")).is_ok_and(|manifest| {
        manifest
            .lines()
            .any(|line| line.trim_start().starts_with("[workspace]"))
    })
}
