//! Run metrics: an ordered list of named figures, printed as a table and written as JSON.

use serde_json::{Map, Value};

/// One metric's value.
#[derive(Clone, Debug, PartialEq)]
pub enum MetricValue {
    /// A single figure.
    Number(f64),
    /// A figure per name (per cable, per joint).
    ByName(Vec<(String, f64)>),
    /// A label.
    Text(String),
}

/// A run's metrics, in the order the robot module reports them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Metrics(pub Vec<(String, MetricValue)>);

impl Metrics {
    /// Adds a number.
    pub fn number(&mut self, key: &str, v: f64) {
        self.0.push((key.to_string(), MetricValue::Number(v)));
    }

    /// Adds a per-name object.
    pub fn by_name(&mut self, key: &str, values: Vec<(String, f64)>) {
        self.0.push((key.to_string(), MetricValue::ByName(values)));
    }

    /// Adds a label.
    pub fn text(&mut self, key: &str, v: &str) {
        self.0
            .push((key.to_string(), MetricValue::Text(v.to_string())));
    }

    /// Looks a number up.
    pub fn get(&self, key: &str) -> Option<f64> {
        self.0.iter().find_map(|(k, v)| match v {
            MetricValue::Number(x) if k == key => Some(*x),
            _ => None,
        })
    }

    /// Looks a label up.
    pub fn get_text(&self, key: &str) -> Option<&str> {
        self.0.iter().find_map(|(k, v)| match v {
            MetricValue::Text(t) if k == key => Some(t.as_str()),
            _ => None,
        })
    }

    /// Looks up one entry of a per-name metric.
    pub fn get_named(&self, key: &str, name: &str) -> Option<f64> {
        self.0.iter().find_map(|(k, v)| match v {
            MetricValue::ByName(xs) if k == key => {
                xs.iter().find(|(n, _)| n == name).map(|(_, x)| *x)
            }
            _ => None,
        })
    }

    /// As a JSON object (keys in order).
    pub fn to_json(&self) -> Value {
        let mut map = Map::new();
        for (k, v) in &self.0 {
            let value = match v {
                MetricValue::Number(x) => num(*x),
                MetricValue::Text(s) => Value::String(s.clone()),
                MetricValue::ByName(xs) => {
                    Value::Object(xs.iter().map(|(n, x)| (n.clone(), num(*x))).collect())
                }
            };
            map.insert(k.clone(), value);
        }
        Value::Object(map)
    }

    /// Rows `(key, formatted value)` for a table, flattening per-name metrics as `key.name`.
    pub fn rows(&self) -> Vec<(String, String)> {
        let mut rows = Vec::new();
        for (k, v) in &self.0 {
            match v {
                MetricValue::Number(x) => rows.push((k.clone(), fmt(*x))),
                MetricValue::Text(s) => rows.push((k.clone(), s.clone())),
                MetricValue::ByName(xs) => {
                    for (n, x) in xs {
                        rows.push((format!("{k}.{n}"), fmt(*x)));
                    }
                }
            }
        }
        rows
    }
}

fn num(x: f64) -> Value {
    serde_json::Number::from_f64(x)
        .map(Value::Number)
        .unwrap_or(Value::Null)
}

/// Formats a figure with 4 significant digits (integers as integers).
pub fn fmt(x: f64) -> String {
    if x.fract() == 0.0 && x.abs() < 1e12 {
        format!("{x:.0}")
    } else if x != 0.0 && (x.abs() < 1e-3 || x.abs() >= 1e6) {
        format!("{x:.3e}")
    } else {
        let digits = (3 - x.abs().log10().floor() as i32).clamp(0, 6) as usize;
        format!("{x:.digits$}")
    }
}
