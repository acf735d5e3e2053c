//! Time against candidate count, from result files: Table I's `table1.json` (T of A, J^R and
//! J^O per candidate set) and `sharedgrasp bench shared --json` (A and J^O at one size).

use std::collections::BTreeMap;
use std::path::Path;

use crate::plots::PlotError;
use crate::plots::timing::TimingSeries;

/// The methods timed, in drawing order, with the names the files give them.
const METHODS: [(&str, &str); 3] = [("A", "A"), ("JR", "J^R"), ("JO", "J^O")];

/// The timing series of every method found in `files`, each point (candidates, ms), sorted by
/// candidate count; a size given twice keeps the last file's value.
pub fn timing_series(files: &[impl AsRef<Path>]) -> Result<Vec<TimingSeries>, PlotError> {
    let mut by_method: BTreeMap<&str, BTreeMap<usize, f64>> = BTreeMap::new();
    for f in files {
        let path = f.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| PlotError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        for (method, n, ms) in points(&text).map_err(|message| PlotError::Input {
            path: path.to_path_buf(),
            message,
        })? {
            by_method.entry(method).or_default().insert(n, ms);
        }
    }
    Ok(METHODS
        .iter()
        .filter_map(|(key, label)| {
            let pts = by_method.get(key)?;
            Some(TimingSeries {
                method: label.to_string(),
                points: pts.iter().map(|(&n, &ms)| (n, ms)).collect(),
            })
        })
        .collect())
}

/// (method, candidates, ms) of one file's text.
fn points(text: &str) -> Result<Vec<(&'static str, usize, f64)>, String> {
    let v: serde_json::Value = serde_json::from_str(text).map_err(|e| format!("not JSON: {e}"))?;
    let count = |v: &serde_json::Value, what: &str| {
        v.as_u64()
            .map(|n| n as usize)
            .ok_or_else(|| format!("{what} is not a count"))
    };
    let ms = |v: &serde_json::Value, what: &str| {
        v.as_f64()
            .filter(|t| t.is_finite() && *t >= 0.0)
            .ok_or_else(|| format!("{what} is not a time in ms"))
    };
    if let Some(rows) = v.get("rows").and_then(|r| r.as_array()) {
        let mut out = Vec::new();
        for (i, row) in rows.iter().enumerate() {
            let method = row["method"].as_str().unwrap_or("");
            let Some((key, _)) = METHODS.iter().find(|(k, _)| *k == method) else {
                continue;
            };
            if row["t_ms"].is_null() {
                continue;
            }
            out.push((
                *key,
                count(&row["candidates"], &format!("rows[{i}].candidates"))?,
                ms(&row["t_ms"], &format!("rows[{i}].t_ms"))?,
            ));
        }
        if out.is_empty() {
            return Err("no timed rows of A, J^R or J^O".into());
        }
        Ok(out)
    } else if v.get("a_ms").is_some() {
        let n = count(&v["candidates"], "candidates")?;
        Ok(vec![
            ("A", n, ms(&v["a_ms"], "a_ms")?),
            ("JO", n, ms(&v["j_ms"], "j_ms")?),
        ])
    } else {
        Err("neither a table1.json (rows) nor `bench shared` JSON (a_ms, j_ms)".into())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table1_and_bench_files_give_their_points() {
        let t = r#"{"rows": [
            {"candidates": 57, "method": "R", "t_ms": null},
            {"candidates": 57, "method": "A", "t_ms": 2.5},
            {"candidates": 57, "method": "JO", "t_ms": 0.5},
            {"candidates": 109, "method": "A", "t_ms": 5.0}]}"#;
        assert_eq!(
            points(t).unwrap(),
            [("A", 57, 2.5), ("JO", 57, 0.5), ("A", 109, 5.0)]
        );
        let b = r#"{"candidates": 352, "a_ms": 9.0, "j_ms": 1.0}"#;
        assert_eq!(points(b).unwrap(), [("A", 352, 9.0), ("JO", 352, 1.0)]);
        assert!(points("{}").is_err());
        assert!(points("[").is_err());
        assert!(points(r#"{"rows": [{"candidates": -1, "method": "A", "t_ms": 1}]}"#).is_err());
    }
}
