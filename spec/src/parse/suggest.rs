//! "Did you mean …?" hints and lists of allowed values.

/// Longest name we try to match (longer input is not a typo).
const MAX_MATCHED_LEN: usize = 64;

/// The closest allowed name within a small edit distance, as a hint.
pub(crate) fn did_you_mean(got: &str, allowed: &[&str]) -> Option<String> {
    closest(got, allowed).map(|name| format!("did you mean `{name}`?"))
}

/// The allowed name closest to `got` (optimal string alignment distance,
/// at most a third of the length, at least 1; case differences are cheap).
pub(crate) fn closest<'n>(got: &str, allowed: &[&'n str]) -> Option<&'n str> {
    if got.len() > MAX_MATCHED_LEN {
        return None;
    }
    let lower = got.to_lowercase();
    allowed
        .iter()
        .map(|name| (strsim::osa_distance(&lower, &name.to_lowercase()), *name))
        .filter(|(d, name)| *d <= (name.chars().count() / 3).max(1))
        .min_by_key(|(d, _)| *d)
        .map(|(_, name)| name)
}

/// "`a`, `b` or `c`".
pub(crate) fn one_of(allowed: &[&str]) -> String {
    let quoted: Vec<String> = allowed.iter().map(|a| format!("`{a}`")).collect();
    match quoted.as_slice() {
        [] => "nothing here".to_string(),
        [one] => one.clone(),
        [init @ .., last] => format!("one of {} or {last}", init.join(", ")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn suggests_near_names_only() {
        let keys = ["mb", "mw", "ks", "cs", "kt", "kind"];
        assert_eq!(closest("kidn", &keys), Some("kind"));
        assert_eq!(closest("MB", &keys), Some("mb"));
        assert_eq!(closest("stiffness", &keys), None);
        let outputs = ["body_acc", "susp_defl", "tire_defl"];
        assert_eq!(closest("susp_def", &outputs), Some("susp_defl"));
        assert_eq!(closest("body_accel", &outputs), Some("body_acc"));
    }

    #[test]
    fn lists_read_naturally() {
        assert_eq!(one_of(&["a"]), "`a`");
        assert_eq!(one_of(&["a", "b", "c"]), "one of `a`, `b` or `c`");
    }
}
