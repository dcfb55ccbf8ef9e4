//! Typed access to a JSON document that remembers where each value sits, so every fault names
//! its JSON path: `vessels[2].zero_d_element_values.R_poiseuille: expected a number, found a
//! string`.

use serde_json::Value;
use std::fmt;

/// A fault in a configuration, at a JSON path (`""` for the document itself).
#[derive(Debug, Clone, PartialEq)]
pub struct ConfigError {
    pub path: String,
    pub message: String,
}

impl ConfigError {
    pub fn new(path: impl Into<String>, message: impl Into<String>) -> Self {
        ConfigError {
            path: path.into(),
            message: message.into(),
        }
    }
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.path.is_empty() {
            write!(f, "{}", self.message)
        } else {
            write!(f, "{}: {}", self.path, self.message)
        }
    }
}

pub type Result<T> = std::result::Result<T, ConfigError>;

/// A JSON value and its path from the document root.
#[derive(Debug, Clone)]
pub struct Node<'a> {
    pub value: &'a Value,
    pub path: String,
}

impl<'a> Node<'a> {
    pub fn root(value: &'a Value) -> Self {
        Node {
            value,
            path: String::new(),
        }
    }

    fn child_path(&self, key: &str) -> String {
        if self.path.is_empty() {
            key.to_string()
        } else {
            format!("{}.{key}", self.path)
        }
    }

    /// The member `key` of this object; a missing key or a non-object is an error.
    pub fn get(&self, key: &str) -> Result<Node<'a>> {
        self.opt(key)?
            .ok_or_else(|| ConfigError::new(self.child_path(key), "missing (this key is required)"))
    }

    /// The member `key` when present (`null` counts as absent).
    pub fn opt(&self, key: &str) -> Result<Option<Node<'a>>> {
        let map = self.object()?;
        Ok(map.get(key).filter(|v| !v.is_null()).map(|value| Node {
            value,
            path: self.child_path(key),
        }))
    }

    pub fn object(&self) -> Result<&'a serde_json::Map<String, Value>> {
        self.value
            .as_object()
            .ok_or_else(|| self.expected("an object"))
    }

    /// The elements of this array, each with its `[i]` path.
    pub fn items(&self) -> Result<Vec<Node<'a>>> {
        let list = self
            .value
            .as_array()
            .ok_or_else(|| self.expected("an array"))?;
        Ok(list
            .iter()
            .enumerate()
            .map(|(i, value)| Node {
                value,
                path: format!("{}[{i}]", self.path),
            })
            .collect())
    }

    pub fn number(&self) -> Result<f64> {
        match self.value.as_f64() {
            Some(x) if x.is_finite() => Ok(x),
            _ => Err(self.expected("a number")),
        }
    }

    pub fn string(&self) -> Result<&'a str> {
        self.value.as_str().ok_or_else(|| self.expected("a string"))
    }

    pub fn boolean(&self) -> Result<bool> {
        self.value
            .as_bool()
            .ok_or_else(|| self.expected("true or false"))
    }

    /// A whole number (svZeroD's counts and ids), given as `3` or `3.0`.
    pub fn integer(&self) -> Result<i64> {
        match self.value.as_i64() {
            Some(i) => Ok(i),
            None => match self.value.as_f64() {
                Some(x) if x.fract() == 0.0 && x.abs() < 9e15 => Ok(x as i64),
                _ => Err(self.expected("a whole number")),
            },
        }
    }

    /// A list of numbers, or one number taken as a list of one.
    pub fn numbers(&self) -> Result<Vec<f64>> {
        if self.value.is_number() {
            return Ok(vec![self.number()?]);
        }
        self.items()?.iter().map(Node::number).collect()
    }

    pub fn get_number(&self, key: &str) -> Result<f64> {
        self.get(key)?.number()
    }

    pub fn opt_number(&self, key: &str) -> Result<Option<f64>> {
        self.opt(key)?.map(|n| n.number()).transpose()
    }

    pub fn get_string(&self, key: &str) -> Result<&'a str> {
        self.get(key)?.string()
    }

    pub fn opt_bool(&self, key: &str) -> Result<Option<bool>> {
        self.opt(key)?.map(|n| n.boolean()).transpose()
    }

    pub fn opt_integer(&self, key: &str) -> Result<Option<i64>> {
        self.opt(key)?.map(|n| n.integer()).transpose()
    }

    /// Refuse members other than `allowed` (svZeroD refuses unknown parameters too); keys
    /// starting with `_` are comments and always allowed.
    pub fn only_keys(&self, allowed: &[&str]) -> Result<()> {
        for key in self.object()?.keys() {
            if !key.starts_with('_') && !allowed.contains(&key.as_str()) {
                return Err(ConfigError::new(
                    self.child_path(key),
                    format!(
                        "unknown parameter (expected one of: {})",
                        allowed.join(", ")
                    ),
                ));
            }
        }
        Ok(())
    }

    pub fn error(&self, message: impl Into<String>) -> ConfigError {
        ConfigError::new(self.path.clone(), message)
    }

    fn expected(&self, what: &str) -> ConfigError {
        self.error(format!("expected {what}, found {}", describe(self.value)))
    }
}

/// `a string`, `a number`, … for error messages.
fn describe(value: &Value) -> &'static str {
    match value {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_name_the_fault() {
        let v: Value = serde_json::from_str(r#"{"vessels":[{"a":1},{"a":"x"}]}"#).unwrap();
        let root = Node::root(&v);
        let items = root.get("vessels").unwrap().items().unwrap();
        assert_eq!(items[0].get_number("a").unwrap(), 1.0);
        let e = items[1].get_number("a").unwrap_err();
        assert_eq!(
            e.to_string(),
            "vessels[1].a: expected a number, found a string"
        );
        let e = items[0].get_number("b").unwrap_err();
        assert_eq!(
            e.to_string(),
            "vessels[0].b: missing (this key is required)"
        );
    }

    #[test]
    fn unknown_keys_are_refused_but_comments_pass() {
        let v: Value = serde_json::from_str(r#"{"R":1,"_note":"x","Rx":2}"#).unwrap();
        let e = Node::root(&v).only_keys(&["R"]).unwrap_err();
        assert_eq!(e.path, "Rx");
    }
}
