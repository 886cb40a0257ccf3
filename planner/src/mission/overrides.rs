//! `KEY=VALUE` overrides of mission fields, as `mason run --set planner.ugv_trip_load=4` takes
//! them: the key is the field's dotted path in the mission file, the value a TOML value (a bare
//! word that is not one is taken as a string). An override that names no field of the mission, or
//! whose value the field cannot hold, is an error that says which, never ignored.

use super::Mission;

/// One `KEY=VALUE` override.
#[derive(Debug, Clone, PartialEq)]
pub struct Override {
    /// The field's dotted path, e.g. `planner.separation.horizon_secs`.
    pub key: String,
    pub value: toml::Value,
}

/// An override that could not be applied: the text as given and what was wrong.
#[derive(Debug, thiserror::Error)]
#[error("--set {given}: {message}")]
pub struct OverrideError {
    pub given: String,
    pub message: String,
}

impl std::str::FromStr for Override {
    type Err = OverrideError;

    fn from_str(given: &str) -> Result<Override, OverrideError> {
        let error = |message: &str| OverrideError {
            given: given.to_string(),
            message: message.to_string(),
        };
        let (key, text) = given
            .split_once('=')
            .ok_or_else(|| error("expected KEY=VALUE, e.g. planner.ugv_trip_load=4"))?;
        let key = key.trim();
        if key.is_empty() || key.split('.').any(str::is_empty) {
            return Err(error(
                "expected a dotted field path before `=`, e.g. rules.time_limit_secs",
            ));
        }
        let text = text.trim();
        let value = match toml::from_str::<toml::Table>(&format!("value = {text}")) {
            Ok(mut table) => table
                .remove("value")
                .ok_or_else(|| error("expected a value after `=`"))?,
            Err(_) if !text.is_empty() => toml::Value::String(text.to_string()),
            Err(_) => return Err(error("expected a value after `=`")),
        };
        Ok(Override {
            key: key.to_string(),
            value,
        })
    }
}

impl std::fmt::Display for Override {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}={}", self.key, self.value)
    }
}

impl Mission {
    /// The mission with each override applied in turn. The result is not validated: the caller
    /// validates it as it would a file.
    pub fn with_overrides(&self, overrides: &[Override]) -> Result<Mission, OverrideError> {
        let mut mission = self.clone();
        for o in overrides {
            mission = mission.with_override(o)?;
        }
        Ok(mission)
    }

    fn with_override(&self, o: &Override) -> Result<Mission, OverrideError> {
        let error = |message: String| OverrideError {
            given: o.to_string(),
            message,
        };
        let mut table = toml::Table::try_from(self).map_err(|e| error(e.to_string()))?;
        let path: Vec<&str> = o.key.split('.').collect();
        let (leaf, parents) = path.split_last().ok_or_else(|| error("an empty key".into()))?;
        let mut at = &mut table;
        for (depth, name) in parents.iter().enumerate() {
            at = match at.get_mut(*name) {
                Some(toml::Value::Table(inner)) => inner,
                Some(_) => {
                    return Err(error(format!(
                        "`{}` is a value, not a table",
                        path[..=depth].join(".")
                    )));
                }
                None => {
                    return Err(error(format!(
                        "the mission has no field `{}`",
                        path[..=depth].join(".")
                    )));
                }
            };
        }
        at.insert((*leaf).to_string(), o.value.clone());
        let mission: Mission = table
            .try_into()
            .map_err(|e: toml::de::Error| error(e.message().trim().to_string()))?;
        // A key the model does not keep (a field it has not, inside a map that takes any key)
        // would vanish without a trace: say so instead.
        let kept = toml::Table::try_from(&mission).map_err(|e| error(e.to_string()))?;
        let mut found = Some(&kept);
        for name in parents {
            found = found.and_then(|t| t.get(*name)).and_then(toml::Value::as_table);
        }
        if found.and_then(|t| t.get(*leaf)).is_none() {
            return Err(error(format!("the mission has no field `{}`", o.key)));
        }
        Ok(mission)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn set(given: &str) -> Result<Mission, OverrideError> {
        let o: Override = given.parse()?;
        Mission::default().with_overrides(&[o])
    }

    #[test]
    fn an_override_sets_the_field_it_names() {
        let m = set("planner.ugv_trip_load=4").unwrap();
        assert_eq!(m.planner.ugv_trip_load, 4);
        let m = set("corridors.altitudes_m=[3.0, 5.5, 8.0]").unwrap();
        assert_eq!(m.corridors.altitudes_m, vec![3.0, 5.5, 8.0]);
        let m = set("seed = 7").unwrap();
        assert_eq!(m.seed, 7);
    }

    #[test]
    fn an_unknown_field_is_named() {
        let e = set("planner.ugv_trip_lod=4").unwrap_err().to_string();
        assert!(e.contains("planner.ugv_trip_lod=4"), "{e}");
        assert!(e.contains("ugv_trip_lod"), "{e}");
        let e = set("plannr.ugv_trip_load=4").unwrap_err().to_string();
        assert!(e.contains("no field `plannr`"), "{e}");
        let e = set("seed.x=4").unwrap_err().to_string();
        assert!(e.contains("`seed` is a value"), "{e}");
    }

    #[test]
    fn a_value_of_the_wrong_kind_is_an_error_not_a_default() {
        let e = set("planner.ugv_trip_load=many").unwrap_err().to_string();
        assert!(e.contains("planner.ugv_trip_load"), "{e}");
        assert!("planner.ugv_trip_load".parse::<Override>().is_err());
        assert!("=4".parse::<Override>().is_err());
        assert!("planner.ugv_trip_load=".parse::<Override>().is_err());
    }
}
