//! Settings as Python gives them: keyword arguments converted by the library's settings table.

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use vsao::settings::{setting, Kind, Preset, Value, SETTINGS};
use vsao::Settings;

use crate::{py_err, value_error};

/// Every keyword `render` takes as a setting: the preset, then the table's settings in its order
/// ([`vsao::settings::SETTINGS`]) but the radius, which is `render`'s own argument.
pub(crate) fn setting_keywords() -> Vec<&'static str> {
    std::iter::once("preset").chain(SETTINGS.iter().map(|e| e.name()).filter(|n| *n != "radius")).collect()
}
pub(crate) fn int_setting(key: &str, v: &Bound<'_, PyAny>) -> PyResult<u32> {
    let expected = || value_error(format!("invalid setting: `{key}` expects an integer in [0, {}], got {}", u32::MAX, type_name(v)));
    if v.is_instance_of::<pyo3::types::PyBool>() {
        return Err(expected());
    }
    let n: i128 = v.extract().map_err(|_| expected())?;
    u32::try_from(n).map_err(|_| value_error(format!("invalid setting: `{key}` {n} is outside [0, {}]", u32::MAX)))
}

fn float_setting(key: &str, v: &Bound<'_, PyAny>) -> PyResult<f32> {
    let x: f64 = v.extract().map_err(|_| value_error(format!("invalid setting: `{key}` expects a number, got {}", type_name(v))))?;
    Ok(x as f32)
}

fn str_setting(key: &str, v: &Bound<'_, PyAny>) -> PyResult<String> {
    v.extract().map_err(|_| value_error(format!("invalid setting: `{key}` expects a string, got {}", type_name(v))))
}

fn bool_setting(key: &str, v: &Bound<'_, PyAny>) -> PyResult<bool> {
    if let Ok(s) = v.extract::<String>() {
        return match s.as_str() {
            "on" => Ok(true),
            "off" => Ok(false),
            _ => Err(value_error(format!("invalid setting: `{key}` {s:?}: expected True, False, \"on\" or \"off\""))),
        };
    }
    v.extract::<bool>().map_err(|_| value_error(format!("invalid setting: `{key}` expects True or False, got {}", type_name(v))))
}

pub(crate) fn type_name(v: &Bound<'_, PyAny>) -> String {
    v.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "an unknown type".into())
}

/// The settings of a preset (`default` unless `preset` is given), with each keyword's value, then
/// checked as a whole, as the CLI builds them from its flags.
pub(crate) fn settings_of(kwargs: Option<&Bound<'_, PyDict>>, radius: f32, default: Preset) -> PyResult<Settings> {
    let preset = match kwargs.map(|k| k.get_item("preset")).transpose()?.flatten() {
        Some(p) => Preset::parse(&str_setting("preset", &p)?).map_err(py_err)?,
        None => default,
    };
    let mut s = preset.settings();
    s.radius = radius;
    for (k, v) in kwargs.into_iter().flat_map(|k| k.iter()) {
        let key: String = k.extract()?;
        if key == "preset" {
            continue;
        }
        let Some(entry) = setting(&key).filter(|e| e.name() != "radius") else {
            let known = setting_keywords().join(", ");
            return Err(value_error(format!("invalid setting: unknown keyword `{key}`; the settings are {known}")));
        };
        let value = match entry.kind {
            Kind::Integer { .. } => Value::Integer(int_setting(&key, &v)?),
            // None or "auto": the library's rule.
            Kind::Number { auto: true, .. } if v.is_none() || v.extract::<String>().is_ok_and(|s| s == "auto") => Value::Auto,
            Kind::Number { .. } => Value::Number(float_setting(&key, &v)?),
            Kind::Switch => Value::Switch(bool_setting(&key, &v)?),
            Kind::Choice { .. } => entry.parse(&str_setting(&key, &v)?).map_err(py_err)?,
        };
        entry.set(&mut s, value).map_err(py_err)?;
    }
    s.validate().map_err(py_err)?;
    Ok(s)
}

/// The settings table as Python reads it: a tuple of dicts, one a setting, with its `name`, `kind`
/// ("integer", "number", "switch" or "choice"), `choices` (a choice's names), `auto` (whether
/// None / "auto" is accepted), `expected`, `help` and `applies`.
pub(crate) fn setting_table(py: Python<'_>) -> PyResult<Bound<'_, PyTuple>> {
    let rows = SETTINGS
        .iter()
        .map(|e| {
            let d = PyDict::new(py);
            d.set_item("name", e.name())?;
            let (kind, choices, auto): (&str, &[&str], bool) = match e.kind {
                Kind::Integer { .. } => ("integer", &[], false),
                Kind::Number { auto, .. } => ("number", &[], auto),
                Kind::Switch => ("switch", &[], false),
                Kind::Choice { names, .. } => ("choice", names, false),
            };
            d.set_item("kind", kind)?;
            d.set_item("choices", PyTuple::new(py, choices)?)?;
            d.set_item("auto", auto)?;
            d.set_item("expected", e.expected())?;
            d.set_item("help", e.help)?;
            d.set_item("applies", e.applies.label())?;
            Ok(d)
        })
        .collect::<PyResult<Vec<_>>>()?;
    PyTuple::new(py, rows)
}
