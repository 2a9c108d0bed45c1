//! Independent replicas of one run (packings from consecutive seeds, everything else the same):
//! their summaries combined into the mean, the error from the scatter across replicas, and the
//! block error within them, so that the two can be compared.

use crate::SimError;
use crate::measure::summary::{ShearSummary, flat_json};

/// The summaries of `R >= 1` replicas as one flat JSON object. For each estimated quantity
/// `KEY`: `KEY`, the mean over the replicas; `KEY_err`, the block error of that mean,
/// `sqrt(sum e_i^2) / R`; `KEY_replica_err`, the standard error across the replicas,
/// `s / sqrt(R)` with `s` their sample standard deviation (null for one replica). Other numbers
/// are averaged, other values taken from the first replica. `replicas` is R, and
/// `mu_eq7_total_replica_chi2` is `sum (x_i - mean)^2 / e_i^2` over the replicas' Eq. 7 friction,
/// chi-squared with `R - 1` degrees of freedom where the block errors are right.
pub fn combine(summaries: &[ShearSummary]) -> Result<serde_json::Value, SimError> {
    let flats: Vec<serde_json::Map<String, serde_json::Value>> = summaries
        .iter()
        .filter_map(|s| flat_json(s).as_object().cloned())
        .collect();
    let Some(first) = flats.first() else {
        return Err(SimError::Invalid(
            "replicas = 0: at least one replica is needed".into(),
        ));
    };
    let r = flats.len() as f64;
    let numbers = |key: &str| -> Option<Vec<f64>> {
        flats
            .iter()
            .map(|f| f.get(key).and_then(serde_json::Value::as_f64))
            .collect()
    };
    let mut out = serde_json::Map::new();
    for (key, value) in first {
        if key.ends_with("_err") && first.contains_key(key.trim_end_matches("_err")) {
            continue;
        }
        let Some(x) = numbers(key) else {
            out.insert(key.clone(), value.clone());
            continue;
        };
        let mean = x.iter().sum::<f64>() / r;
        out.insert(key.clone(), mean.into());
        let error_key = format!("{key}_err");
        if first.contains_key(&error_key) {
            let block = numbers(&error_key)
                .map(|e| e.iter().map(|e| e * e).sum::<f64>().sqrt() / r)
                .unwrap_or(f64::NAN);
            out.insert(error_key, number(block));
            let spread = if x.len() > 1 {
                (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (r - 1.0)).sqrt() / r.sqrt()
            } else {
                f64::NAN
            };
            out.insert(format!("{key}_replica_err"), number(spread));
        }
    }
    out.insert("replicas".into(), flats.len().into());
    let chi2 = match (numbers("mu_eq7_total"), numbers("mu_eq7_total_err")) {
        (Some(x), Some(e)) if x.len() > 1 => {
            let mean = x.iter().sum::<f64>() / r;
            x.iter()
                .zip(&e)
                .map(|(x, e)| ((x - mean) / e).powi(2))
                .sum::<f64>()
        }
        _ => f64::NAN,
    };
    out.insert("mu_eq7_total_replica_chi2".into(), number(chi2));
    Ok(serde_json::Value::Object(out))
}

/// A JSON number, or null where it is not finite.
fn number(x: f64) -> serde_json::Value {
    if x.is_finite() {
        x.into()
    } else {
        serde_json::Value::Null
    }
}
