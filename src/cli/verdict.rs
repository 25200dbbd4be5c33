//! The verdict of every subcommand: exit 3 when anything it wrote failed a check.
//!
//! A subcommand serialises its report to JSON and hands it to [`finish`], which finds every
//! check anywhere in it (any object with `name`, `value`, `tolerance` and a boolean `pass`,
//! nested lists and stage reports included), sets the top-level `all_checks_passed` to their
//! conjunction, prints one line per failed check on stderr
//! (`check NAME: value V > tolerance T (detail)`) and returns the exit code: 0 when every check
//! passed, 3 otherwise. With `--lenient` the report says `"lenient": true`, the failed checks
//! are still printed, and the exit code is 0.
use serde_json::Value;

/// Every check object found in `v` (depth first, in document order).
pub fn checks_in(v: &Value) -> Vec<&serde_json::Map<String, Value>> {
    let mut out = Vec::new();
    collect(v, &mut out);
    out
}

fn is_check(m: &serde_json::Map<String, Value>) -> bool {
    m.contains_key("name") && m.contains_key("value") && m.contains_key("tolerance") && matches!(m.get("pass"), Some(Value::Bool(_)))
}

fn collect<'a>(v: &'a Value, out: &mut Vec<&'a serde_json::Map<String, Value>>) {
    match v {
        Value::Object(m) => {
            if is_check(m) {
                out.push(m);
            }
            for (_, x) in m {
                collect(x, out);
            }
        }
        Value::Array(a) => a.iter().for_each(|x| collect(x, out)),
        _ => {}
    }
}

/// The stderr line of one failed check object, in the library's format
/// ([`conformal::report::failed_check_line`]); a check-like object that is not exactly a
/// `Check` (missing detail, non-numeric value) is read field by field.
pub fn failed_line(m: &serde_json::Map<String, Value>) -> String {
    let c = serde_json::from_value::<conformal::report::Check>(Value::Object(m.clone())).unwrap_or_else(|_| {
        let num = |k: &str| m.get(k).and_then(Value::as_f64).unwrap_or(f64::NAN);
        let text = |k: &str| m.get(k).and_then(Value::as_str).unwrap_or("?").to_string();
        let detail = m.get("detail").and_then(Value::as_str).unwrap_or("").to_string();
        conformal::report::Check { name: text("name"), value: num("value"), tolerance: num("tolerance"), pass: false, detail, reason: String::new() }
    });
    conformal::report::failed_check_line(&c)
}

/// Apply the verdict to a report: set `all_checks_passed` (and `lenient`) at the top level,
/// print the failed checks on stderr, and return the exit code (0 clean or lenient, 3 failed).
/// Every subcommand's output starts here, so the progress spinner is removed first.
pub fn finish(report: &mut Value, lenient: bool) -> i32 {
    super::progress::clear();
    let failed: Vec<String> = checks_in(report)
        .into_iter()
        .filter(|m| m.get("pass") == Some(&Value::Bool(false)))
        .map(failed_line)
        .collect();
    for l in &failed {
        eprintln!("{l}");
    }
    if let Value::Object(m) = report {
        m.insert("all_checks_passed".into(), Value::Bool(failed.is_empty()));
        m.insert("lenient".into(), Value::Bool(lenient));
    }
    if failed.is_empty() || lenient {
        0
    } else {
        3
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn nested_failed_check_sets_verdict_and_exit_3() {
        let mut r = json!({
            "all_checks_passed": true,
            "checks": [{"name": "a", "value": 0.0, "tolerance": 1.0, "pass": true, "detail": ""}],
            "layout": {"stages": [{"checks": [{"name": "b", "value": 2.0, "tolerance": 1.0, "pass": false, "detail": "x"}]}]}
        });
        assert_eq!(finish(&mut r.clone(), false), 3);
        assert_eq!(finish(&mut r, true), 0);
        assert_eq!(r["all_checks_passed"], json!(false));
        let mut ok = json!({"checks": [{"name": "a", "value": 0.0, "tolerance": 1.0, "pass": true, "detail": ""}]});
        assert_eq!(finish(&mut ok, false), 0);
        assert_eq!(ok["all_checks_passed"], json!(true));
    }
}
