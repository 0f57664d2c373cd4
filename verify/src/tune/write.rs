//! The tuned copy of a spec: the original text with only the tuned values (and the name)
//! changed, comments and layout kept (toml_edit).

use toml_edit::{DocumentMut, Item, Value};

use spec::{Cost, Weight};

use super::Knob;
use crate::controllers::ControllerKind;
use crate::error::{Result, VerifyError};

/// `source` (the text of a spec of plant inputs `inputs` and cost `cost`) with every knob set
/// to its value and `name` renamed to
/// `new_name` (a tuned design is a new module, so it must not take the original's name).
/// With several inputs, `qu` and `qdu` are written in the form the spec gives them (a table
/// by input name, an array, or one number while every input's value is the same).
pub fn tuned_spec(
    source: &str,
    inputs: &[String],
    cost: &Cost,
    controller: ControllerKind,
    knobs: &[Knob],
    values: &[f64],
    new_name: &str,
) -> Result<String> {
    let mut doc: DocumentMut = source
        .parse()
        .map_err(|e| VerifyError::Spec(format!("the spec is not valid TOML: {e}")))?;
    set(&mut doc, &["name"], None, Value::from(new_name))?;
    let mut tuned = cost.clone();
    for (knob, &v) in knobs.iter().zip(values) {
        let controller = controller.name();
        match *knob {
            Knob::Weight(Weight::Q(k)) => {
                set(&mut doc, &["mpc", "cost", "q"], Some(k), Value::from(v))?
            }
            Knob::Weight(w @ (Weight::Qu(_) | Weight::Qdu(_))) if inputs.len() == 1 => {
                let key = if matches!(w, Weight::Qu(_)) {
                    "qu"
                } else {
                    "qdu"
                };
                set(&mut doc, &["mpc", "cost", key], None, Value::from(v))?
            }
            Knob::Weight(w) => {
                if let Some(slot) = tuned.weight_mut(w) {
                    *slot = v;
                }
            }
            Knob::Gain(k) => set_gain(&mut doc, k, v)?,
            Knob::Alpha1 => set(
                &mut doc,
                &["controllers", controller, "alpha1"],
                None,
                Value::from(v),
            )?,
            Knob::Alpha2 => set(
                &mut doc,
                &["controllers", controller, "alpha2"],
                None,
                Value::from(v),
            )?,
            Knob::Np => {
                let np = v as i64;
                set(
                    &mut doc,
                    &["mpc", "prediction_horizon"],
                    None,
                    Value::from(np),
                )?;
                let nc = doc["mpc"]["control_horizon"].as_integer();
                if let Some(nc) = nc.filter(|nc| *nc >= np) {
                    let _ = nc;
                    set(
                        &mut doc,
                        &["mpc", "control_horizon"],
                        None,
                        Value::from(np - 1),
                    )?;
                }
            }
        }
    }
    if inputs.len() > 1 {
        for (key, tuned, given) in [("qu", &tuned.qu, &cost.qu), ("qdu", &tuned.qdu, &cost.qdu)] {
            if tuned != given {
                set_per_input(&mut doc, key, inputs, tuned)?;
            }
        }
    }
    Ok(doc.to_string())
}

/// `[mpc.cost] key` set to one value per input, `values`, in the form the spec writes it: a
/// table's entries by input name, an array's elements, or one number (an array when the
/// values differ, or when the spec does not write the key).
fn set_per_input(
    doc: &mut DocumentMut,
    key: &str,
    inputs: &[String],
    values: &[f64],
) -> Result<()> {
    let path = ["mpc", "cost", key];
    let item = doc
        .get_mut("mpc")
        .and_then(|t| t.get_mut("cost"))
        .and_then(|t| t.get_mut(key));
    if let Some(table) = item.and_then(Item::as_table_like_mut) {
        for (name, &v) in inputs.iter().zip(values) {
            if let Some(slot) = table.get_mut(name).and_then(Item::as_value_mut) {
                let decor = slot.decor().clone();
                *slot = Value::from(v);
                *slot.decor_mut() = decor;
            } else {
                table.insert(name, Item::Value(Value::from(v)));
            }
        }
        return Ok(());
    }
    let given = doc
        .get("mpc")
        .and_then(|t| t.get("cost"))
        .and_then(|t| t.get(key));
    let (is_array, is_number) = (
        given.is_some_and(Item::is_array),
        given.is_some_and(|v| v.is_float() || v.is_integer()),
    );
    if is_array {
        for (i, &v) in values.iter().enumerate() {
            set(doc, &path, Some(i), Value::from(v))?;
        }
        return Ok(());
    }
    let new = match values {
        [first, rest @ ..] if is_number && rest.iter().all(|v| v == first) => Value::from(*first),
        _ => Value::Array(values.iter().copied().collect()),
    };
    set(doc, &path, None, new)
}

/// The flags of `verify tune` whose value is a path.
const PATH_FLAGS: &[&str] = &["--out", "--svg"];

/// The flags of `verify tune` that take no value.
const SWITCHES: &[&str] = &["--nominal-at-rest"];

/// The first line of a tuned spec, how it was made: ``# Written by `verify <args>`: a copy of
/// <spec> with only the tuned values and the name changed.``, `args` being the command's
/// arguments after the program (from `tune` on). Every path in it — the spec, `--out`,
/// `--svg`, in either `--out PATH` or `--out=PATH` form — is named as [`spec::source_name`]
/// names a spec (relative to the workspace root, the file name alone outside a workspace),
/// as the `@generated` line of a module does, so the written bytes do not depend on the
/// machine or the directory the command ran in; every argument is escaped
/// ([`spec::text::escape`]) and shell-quoted when it needs it, so the line stays one comment.
pub fn provenance_line(args: &[std::ffi::OsString], spec_path: &std::path::Path) -> String {
    let named = |path: &std::ffi::OsStr| spec::source_name(std::path::Path::new(path));
    let mut words = Vec::new();
    let mut rest = args.iter();
    if let Some(command) = rest.next() {
        words.push(command.to_string_lossy().into_owned());
    }
    while let Some(arg) = rest.next() {
        let text = arg.to_string_lossy();
        let inline = text
            .split_once('=')
            .filter(|(flag, _)| flag.starts_with("--"));
        if let Some((flag, value)) = inline {
            if PATH_FLAGS.contains(&flag) {
                words.push(format!("{flag}={}", named(value.as_ref())));
            } else {
                words.push(text.into_owned());
            }
        } else if PATH_FLAGS.contains(&text.as_ref()) {
            words.push(text.into_owned());
            words.extend(rest.next().map(|path| named(path)));
        } else if text.starts_with("--") {
            let takes_value = !SWITCHES.contains(&text.as_ref());
            words.push(text.into_owned());
            if takes_value {
                words.extend(rest.next().map(|v| v.to_string_lossy().into_owned()));
            }
        } else {
            // the one positional argument: the spec
            words.push(named(arg));
        }
    }
    let command: Vec<String> = words.iter().map(|w| shell_word(w)).collect();
    format!(
        "# Written by `verify {}`: a copy of {} with only the tuned values and the name changed.",
        command.join(" "),
        spec::text::escape(&named(spec_path.as_os_str()))
    )
}

/// `word` escaped, and in single quotes unless it is only letters, digits and `-_./,=:`.
fn shell_word(word: &str) -> String {
    let word = spec::text::escape(word);
    if word
        .chars()
        .all(|c| c.is_ascii_alphanumeric() || "-_./,=:".contains(c))
    {
        word.into_owned()
    } else {
        format!("'{}'", word.replace('\'', "'\\''"))
    }
}

/// Replace the value at `path` (element `index` of an array there), keeping its comments.
fn set(doc: &mut DocumentMut, path: &[&str], index: Option<usize>, new: Value) -> Result<()> {
    let missing = || VerifyError::Spec(format!("the spec has no `{}` to write", path.join(".")));
    let (last, parents) = path.split_last().ok_or_else(missing)?;
    let mut table = doc.as_table_mut() as &mut dyn toml_edit::TableLike;
    for key in parents {
        table = table
            .get_mut(key)
            .and_then(Item::as_table_like_mut)
            .ok_or_else(missing)?;
    }
    let item = table.get_mut(last);
    let slot: &mut Value = match (item, index) {
        (Some(item), None) => match item.as_value_mut() {
            Some(v) => v,
            None => return Err(missing()),
        },
        (Some(item), Some(i)) => item
            .as_array_mut()
            .and_then(|a| a.get_mut(i))
            .ok_or_else(missing)?,
        (None, None) => {
            table.insert(last, Item::Value(new));
            return Ok(());
        }
        (None, Some(_)) => return Err(missing()),
    };
    let decor = slot.decor().clone();
    *slot = new;
    *slot.decor_mut() = decor;
    Ok(())
}

/// The gain of `[[fuzzy.table]]` number `k`.
fn set_gain(doc: &mut DocumentMut, k: usize, v: f64) -> Result<()> {
    let missing = || VerifyError::Spec(format!("the spec has no fuzzy table {k} to write"));
    let table = doc["fuzzy"]["table"]
        .as_array_of_tables_mut()
        .and_then(|a| a.get_mut(k))
        .ok_or_else(missing)?;
    let slot = table
        .get_mut("gain")
        .and_then(Item::as_value_mut)
        .ok_or_else(missing)?;
    let decor = slot.decor().clone();
    *slot = Value::from(v);
    *slot.decor_mut() = decor;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn one_input() -> Vec<String> {
        vec!["force".into()]
    }

    fn cost(qu: &[f64], qdu: &[f64]) -> Cost {
        Cost {
            outputs: vec![0, 1, 2],
            q: vec![50.0, 50.0, 60.0],
            qu: qu.to_vec(),
            qdu: qdu.to_vec(),
            output_scale: vec![1.0; 3],
            input_scale: vec![1.0; qu.len()],
            reference: Vec::new(),
            reference_preview: false,
            reference_range: Vec::new(),
        }
    }

    /// With several inputs each input's `qu`, `qdu` is its own knob, written in the form the
    /// spec gives the key: a table's entries, an array's elements, one number while the
    /// values agree (an array once they differ), an array when the key is absent.
    #[test]
    fn per_input_weights_keep_the_spec_s_form() {
        let inputs = vec!["front".to_string(), "rear".to_string()];
        let text = "name = \"car\"\n\n[mpc.cost]\nq = [1.0, 2.0, 3.0]\n\
            qu = { front = 0.5, rear = 0.25 } # by input\nqdu = 2.0 # both\n";
        let given = cost(&[0.5, 0.25], &[2.0, 2.0]);
        let write = |knobs: &[Knob], values: &[f64]| {
            tuned_spec(
                text,
                &inputs,
                &given,
                ControllerKind::Mpc,
                knobs,
                values,
                "t",
            )
            .unwrap()
        };
        let out = write(&[Knob::Weight(Weight::Qu(1))], &[0.125]);
        assert!(
            out.contains("qu = { front = 0.5, rear = 0.125 } # by input"),
            "{out}"
        );
        assert!(out.contains("qdu = 2.0 # both"), "{out}");
        let out = write(
            &[Knob::Weight(Weight::Qdu(0)), Knob::Weight(Weight::Qdu(1))],
            &[3.0, 3.0],
        );
        assert!(out.contains("qdu = 3.0 # both"), "{out}");
        let out = write(&[Knob::Weight(Weight::Qdu(0))], &[3.0]);
        assert!(out.contains("qdu = [3.0, 2.0] # both"), "{out}");
        let arrays = text.replace("{ front = 0.5, rear = 0.25 }", "[0.5, 0.25]");
        let out = tuned_spec(
            &arrays,
            &inputs,
            &given,
            ControllerKind::Mpc,
            &[Knob::Weight(Weight::Qu(0))],
            &[4.0],
            "t",
        )
        .unwrap();
        assert!(out.contains("qu = [4.0, 0.25] # by input"), "{out}");
        let absent = text.replace("qdu = 2.0 # both\n", "");
        let out = tuned_spec(
            &absent,
            &inputs,
            &given,
            ControllerKind::Mpc,
            &[Knob::Weight(Weight::Qdu(1))],
            &[7.0],
            "t",
        )
        .unwrap();
        assert!(out.contains("qdu = [2.0, 7.0]"), "{out}");
    }

    const SPEC: &str = "name = \"car\" # the module\n\n[mpc]\nprediction_horizon = 10 # Np\n\
        control_horizon = 2\n\n[mpc.cost]\nq = [50.0, 50.0, 60.0] # q1..q3\nqu = 0.01 # on N\n\
        qdu = 1.5\n\n[controllers.tsfo_mpc]\nalpha1 = 0.9\n\n[[fuzzy.table]]\nweight = \"q1\"\n\
        gain = 50.0 # Table 2\n";

    #[test]
    fn only_the_tuned_values_change_and_comments_stay() {
        let knobs = [
            Knob::Weight(Weight::Q(1)),
            Knob::Weight(Weight::Qu(0)),
            Knob::Gain(0),
            Knob::Alpha1,
            Knob::Alpha2,
            Knob::Np,
        ];
        let values = [7.5, 0.002, 12.0, 0.8, 0.7, 25.0];
        let out = tuned_spec(
            SPEC,
            &one_input(),
            &cost(&[0.01], &[1.5]),
            ControllerKind::TsfoMpc,
            &knobs,
            &values,
            "car_tuned",
        )
        .unwrap();
        assert!(out.contains("name = \"car_tuned\" # the module"), "{out}");
        assert!(out.contains("q = [50.0, 7.5, 60.0] # q1..q3"), "{out}");
        assert!(out.contains("qu = 0.002 # on N"), "{out}");
        assert!(out.contains("gain = 12.0 # Table 2"), "{out}");
        assert!(out.contains("alpha1 = 0.8"), "{out}");
        assert!(out.contains("alpha2 = 0.7"), "{out}");
        assert!(out.contains("prediction_horizon = 25 # Np"), "{out}");
        assert!(out.contains("qdu = 1.5\n"), "{out}");
        // every other line is as it was: the six tuned lines of the spec are
        // replaced, and `alpha2` (absent) is inserted
        let replaced = SPEC
            .lines()
            .filter(|l| !out.lines().any(|o| o == *l))
            .count();
        let new = out
            .lines()
            .filter(|l| !SPEC.lines().any(|o| o == *l))
            .count();
        assert_eq!((replaced, new), (6, 7), "{out}");
        assert_eq!(out.lines().count(), SPEC.lines().count() + 1, "{out}");
    }

    /// Absolute paths, in either flag form, are written relative to the workspace (the file
    /// name alone outside it), so the line is the same on every machine and in every
    /// directory; other arguments as given, escaped, quoted when needed.
    #[test]
    fn the_provenance_line_names_no_absolute_path() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let root = std::fs::canonicalize(root).unwrap();
        let spec = root.join("spec/vehicle.toml");
        let outside = std::env::temp_dir().join("tuned-elsewhere");
        let args: Vec<std::ffi::OsString> = vec![
            "tune".into(),
            spec.clone().into(),
            "--out".into(),
            outside.join("tuned.toml").into(),
            format!("--svg={}", root.join("out/trade off.svg").display()).into(),
            "--seeds".into(),
            "5".into(),
            "--nominal-at-rest".into(),
            "--name".into(),
            "car\nx".into(),
            "--hold".into(),
            "tire_load,susp_defl".into(),
        ];
        let line = provenance_line(&args, &spec);
        assert_eq!(
            line,
            "# Written by `verify tune spec/vehicle.toml --out tuned.toml '--svg=out/trade off.svg' \
             --seeds 5 --nominal-at-rest --name 'car\\u{a}x' --hold tire_load,susp_defl`: a copy \
             of spec/vehicle.toml with only the tuned values and the name changed."
        );
        for absolute in [root.to_str().unwrap(), outside.to_str().unwrap()] {
            assert!(!line.contains(absolute), "{line}");
        }
        // the same from a relative spelling of the same files
        let relative: Vec<std::ffi::OsString> = vec![
            "tune".into(),
            "../spec/./vehicle.toml".into(),
            "--out".into(),
            outside.join("tuned.toml").into(),
        ];
        let here = provenance_line(&relative, std::path::Path::new("../spec/./vehicle.toml"));
        assert!(
            here.starts_with(
                "# Written by `verify tune spec/vehicle.toml --out tuned.toml`: a copy of spec/vehicle.toml"
            ),
            "{here}"
        );
    }

    #[test]
    fn a_missing_key_is_an_error() {
        let err = tuned_spec(
            "name = \"x\"\n",
            &one_input(),
            &cost(&[0.01], &[1.5]),
            ControllerKind::Mpc,
            &[Knob::Weight(Weight::Qu(0))],
            &[1.0],
            "y",
        )
        .unwrap_err();
        assert!(err.to_string().contains("mpc.cost.qu"), "{err}");
    }
}
