//! Untrusted text — a name, a key, a path, anything a spec or the file system supplies —
//! made safe to show on a terminal or in a one-line comment.
//!
//! A state named `"a\u001b]0;PWNED\u0007"` must not set the terminal's title when an error
//! names it, and a U+202E in a path must not make the rest of the line read backwards. Every
//! message of `spec`, `synth` and `verify` that shows such text passes it through [`escape`]
//! (or [`escape_path`]) where it is rendered: the characters of [`is_unsafe`] are written as
//! Rust writes them in a `\u{..}` escape.

use std::borrow::Cow;
use std::fmt::Write as _;
use std::path::Path;

/// Whether `c` must never be shown raw: a control character (C0 — newline and tab included
/// — DEL, C1), a bidirectional control (U+202A–U+202E, U+2066–U+2069, U+200E, U+200F,
/// U+061C) or a line or paragraph separator (U+2028, U+2029). These move a terminal's
/// cursor, set its title, clear its screen, end a comment line, or make text read
/// differently from what it is.
pub fn is_unsafe(c: char) -> bool {
    c.is_control() || is_bidi_control(c) || c == '\u{2028}' || c == '\u{2029}'
}

/// Unicode's bidirectional embedding, override, isolate and mark controls.
pub fn is_bidi_control(c: char) -> bool {
    matches!(c, '\u{202A}'..='\u{202E}' | '\u{2066}'..='\u{2069}' | '\u{200E}' | '\u{200F}' | '\u{061C}')
}

/// `text` with every [`is_unsafe`] character written as a Rust `\u{..}` escape (ESC is
/// `\u{1b}`, U+202E is `\u{202e}`, a newline `\u{a}`); everything else unchanged, `\`
/// included. The result holds no unsafe character, so escaping it again changes nothing.
/// Borrowed when there is nothing to escape.
///
/// ```
/// assert_eq!(spec::text::escape("a\u{1b}]0;x\u{7}b"), "a\\u{1b}]0;x\\u{7}b");
/// assert_eq!(spec::text::escape("plain `text`, é, \\"), "plain `text`, é, \\");
/// ```
pub fn escape(text: &str) -> Cow<'_, str> {
    if !text.chars().any(is_unsafe) {
        return Cow::Borrowed(text);
    }
    let mut out = String::with_capacity(text.len() + 8);
    for c in text.chars() {
        push_char(&mut out, c, false);
    }
    Cow::Owned(out)
}

/// [`escape`] of what `value` displays as.
pub fn escape_display(value: impl std::fmt::Display) -> String {
    escape(&value.to_string()).into_owned()
}

/// A path as a message shows it: as typed, [`escape`]d, each byte that is not UTF-8 written
/// `\xNN` (two lowercase hex digits) rather than replaced, so two such paths stay apart.
pub fn escape_path(path: &Path) -> String {
    let mut out = String::new();
    push_os_str(&mut out, path.as_os_str(), false);
    out
}

/// Appends `part` to `out`: [`is_unsafe`] characters as `\u{..}`, bytes that are not UTF-8
/// (Unix) as `\xNN`, unpaired surrogates (Windows) as `\u{d8xx}`; with `escape_backslash`,
/// `\` as `\\` too, which makes the spelling injective: distinct inputs, distinct outputs
/// (what [`crate::source_name`] needs).
pub(crate) fn push_os_str(out: &mut String, part: &std::ffi::OsStr, escape_backslash: bool) {
    #[cfg(unix)]
    {
        use std::os::unix::ffi::OsStrExt;
        for chunk in part.as_bytes().utf8_chunks() {
            for c in chunk.valid().chars() {
                push_char(out, c, escape_backslash);
            }
            for byte in chunk.invalid() {
                let _ = write!(out, "\\x{byte:02x}");
            }
        }
    }
    #[cfg(windows)]
    {
        use std::os::windows::ffi::OsStrExt;
        for unit in char::decode_utf16(part.encode_wide()) {
            match unit {
                Ok(c) => push_char(out, c, escape_backslash),
                Err(e) => {
                    let _ = write!(out, "\\u{{{:x}}}", e.unpaired_surrogate());
                }
            }
        }
    }
    #[cfg(not(any(unix, windows)))]
    for c in part.to_string_lossy().chars() {
        push_char(out, c, escape_backslash);
    }
}

fn push_char(out: &mut String, c: char, escape_backslash: bool) {
    if is_unsafe(c) {
        let _ = write!(out, "{}", c.escape_unicode());
    } else if c == '\\' && escape_backslash {
        out.push_str("\\\\");
    } else {
        out.push(c);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_unsafe_character_is_escaped_and_nothing_else() {
        let cases = [
            (
                "a\u{1b}]0;PWNED\u{7}\u{1b}[2J",
                "a\\u{1b}]0;PWNED\\u{7}\\u{1b}[2J",
            ),
            ("nul\u{0}", "nul\\u{0}"),
            ("bidi\u{202e}txt\u{2066}", "bidi\\u{202e}txt\\u{2066}"),
            (
                "marks\u{200e}\u{200f}\u{61c}",
                "marks\\u{200e}\\u{200f}\\u{61c}",
            ),
            (
                "lines\n\r\u{2028}\u{2029}\u{85}",
                "lines\\u{a}\\u{d}\\u{2028}\\u{2029}\\u{85}",
            ),
            ("tab\tdel\u{7f}", "tab\\u{9}del\\u{7f}"),
            ("plain `é` \\ ü 日本", "plain `é` \\ ü 日本"),
        ];
        for (raw, escaped) in cases {
            let once = escape(raw);
            assert_eq!(once, escaped);
            assert!(!once.chars().any(is_unsafe), "{once:?}");
            assert_eq!(escape(&once), once, "idempotent");
        }
        assert!(matches!(escape("plain"), Cow::Borrowed("plain")));
    }

    #[cfg(unix)]
    #[test]
    fn paths_keep_bytes_that_are_not_utf8_apart() {
        use std::ffi::OsStr;
        use std::os::unix::ffi::OsStrExt;
        let a = escape_path(Path::new(OsStr::from_bytes(b"dir/a\xff.toml")));
        let b = escape_path(Path::new(OsStr::from_bytes(b"dir/a\xfe.toml")));
        assert_eq!(a, "dir/a\\xff.toml");
        assert_ne!(a, b);
        let mut spelled = String::new();
        push_os_str(&mut spelled, OsStr::new("a\\xff\u{1b}"), true);
        assert_eq!(spelled, "a\\\\xff\\u{1b}");
    }
}
