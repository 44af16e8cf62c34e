//! Metrics of a run, read from its summary by name.
//!
//! A metric is a key of [`netcast_core::Summary`] (`effective_time_s`), a dotted path
//! into it (`max_tension_n.mesh`, `energy.closure_rel`, `final_com.position.2`), or
//! one of the derived metrics:
//! - `max_tension_n`: the largest tension of the flight in any thread class, N.

use serde_json::Value;
use std::sync::OnceLock;

/// The metrics a plan keeps when it names none.
pub const DEFAULT_METRICS: &[&str] = &[
    "effective_time_s",
    "effective_distance_m",
    "peak_area_m2",
    "peak_time_s",
    "max_area_m2",
    "max_tension_n",
    "energy.closure_rel",
];

/// The derived metrics, with their meaning.
pub const DERIVED: &[(&str, &str)] = &[("max_tension_n", "largest tension of the flight in any thread class, N")];

/// A metric's value in a summary (as JSON), when it is a number.
///
/// ```
/// let s = serde_json::json!({"effective_time_s": 0.4, "max_tension_n": {"mesh": 3.0, "edge": 9.0}});
/// assert_eq!(netcast_study::metrics::value(&s, "effective_time_s"), Some(0.4));
/// assert_eq!(netcast_study::metrics::value(&s, "max_tension_n"), Some(9.0));
/// assert_eq!(netcast_study::metrics::value(&s, "max_tension_n.mesh"), Some(3.0));
/// ```
pub fn value(summary: &Value, name: &str) -> Option<f64> {
    match summary.get(name) {
        // A table of numbers (the tension classes): its largest value.
        Some(Value::Object(m)) if DERIVED.iter().any(|(d, _)| *d == name) => {
            m.values().filter_map(|x| x.as_f64()).fold(None, |acc: Option<f64>, x| Some(acc.map_or(x, |a| a.max(x))))
        }
        _ => netcast_io::ensemble::value_at(summary, name),
    }
}

/// The summary of a tiny run, to check metric names against: with a target far
/// away, so that the capture keys are in it too
/// ([`netcast_io::ensemble::template_summary`]).
fn template() -> &'static Value {
    static T: OnceLock<Value> = OnceLock::new();
    T.get_or_init(|| serde_json::to_value(netcast_io::ensemble::template_summary(true)).expect("a summary serialises"))
}

/// Checks that a metric names a number in every run's summary.
pub fn check(name: &str) -> Result<(), String> {
    if value(template(), name).is_some() {
        return Ok(());
    }
    let keys: Vec<String> = match template() {
        Value::Object(m) => m
            .iter()
            .filter(|(_, v)| v.is_number() || v.is_object())
            .map(|(k, v)| if v.is_object() { format!("{k}.*") } else { k.clone() })
            .collect(),
        _ => Vec::new(),
    };
    let derived: Vec<&str> = DERIVED.iter().map(|(d, _)| *d).collect();
    Err(format!("not a numeric summary key (summary keys: {}; derived: {})", keys.join(", "), derived.join(", ")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_checked() {
        assert!(check("effective_time_s").is_ok());
        assert!(check("max_tension_n").is_ok());
        assert!(check("max_tension_n.tether").is_ok());
        assert!(check("energy.closure_rel").is_ok());
        assert!(check("capture.captured").is_ok());
        assert!(check("capture.quality").is_ok());
        let e = check("efective_time_s").unwrap_err();
        assert!(e.contains("effective_time_s"), "{e}");
        assert!(check("integrator").is_err()); // a string
        assert!(check("energy").is_err()); // a table that is not a derived metric
    }
}
