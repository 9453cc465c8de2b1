//! Attribute text -> numbers, `$name` substitution and the old-version name upgrade.

use std::collections::HashMap;

/// Parses one finite float.
pub fn float(text: &str) -> Result<f64, String> {
    let t = text.trim();
    match t.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(format!("expected a finite float, found '{t}'")),
        Err(_) => Err(format!("expected a float, found '{t}'")),
    }
}

/// Parses one integer.
pub fn integer(text: &str) -> Result<i64, String> {
    let t = text.trim();
    t.parse::<i64>()
        .map_err(|_| format!("expected an integer, found '{t}'"))
}

/// Parses `true` or `false` (any case, as Mitsuba).
pub fn boolean(text: &str) -> Result<bool, String> {
    let t = text.trim();
    match t.to_ascii_lowercase().as_str() {
        "true" => Ok(true),
        "false" => Ok(false),
        _ => Err(format!("expected 'true' or 'false', found '{t}'")),
    }
}

/// Parses a list of floats separated by commas and/or white space.
pub fn floats(text: &str) -> Result<Vec<f64>, String> {
    text.split(|c: char| c == ',' || c.is_whitespace())
        .filter(|t| !t.is_empty())
        .map(float)
        .collect()
}

/// Parses exactly three floats (`"x, y, z"`).
pub fn vec3(text: &str) -> Result<[f64; 3], String> {
    match floats(text)?.as_slice() {
        [x, y, z] => Ok([*x, *y, *z]),
        v => Err(format!(
            "expected 3 values \"x, y, z\", found {} in '{}'",
            v.len(),
            text.trim()
        )),
    }
}

/// Parses one value (a scalar, broadcast) or three.
pub fn scalar_or_vec3(text: &str) -> Result<[f64; 3], String> {
    match floats(text)?.as_slice() {
        [v] => Ok([*v; 3]),
        [x, y, z] => Ok([*x, *y, *z]),
        v => Err(format!(
            "expected 1 or 3 values, found {} in '{}'",
            v.len(),
            text.trim()
        )),
    }
}

/// Replaces every `$name` (the longest run of letters, digits and `_` after the `$`) by its
/// parameter value. A `$` not followed by such a character is kept. An unknown name is an
/// error (Mitsuba's "undefined parameter"), returned as the name.
pub fn substitute(text: &str, params: &HashMap<String, String>) -> Result<String, String> {
    if !text.contains('$') {
        return Ok(text.to_string());
    }
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(at) = rest.find('$') {
        out.push_str(&rest[..at]);
        let after = &rest[at + 1..];
        let len = after
            .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
            .unwrap_or(after.len());
        if len == 0 {
            out.push('$');
        } else {
            let name = &after[..len];
            out.push_str(params.get(name).ok_or_else(|| name.to_string())?);
        }
        rest = &after[len..];
    }
    out.push_str(rest);
    Ok(out)
}

/// Mitsuba 3's upgrade of a property name from files of version < 2 (camelCase ->
/// snake_case), as measured on Mitsuba 3.9: an upper-case letter right after a lower-case
/// one starts a new word (`_` + lower case), and the upper-case letters that follow it in the
/// same run are lowered too; other upper-case letters are kept. So `intIOR` -> `int_ior`,
/// `maxDepth` -> `max_depth`, `fooBARBaz1X` -> `foo_barbaz1X`, `XYz` -> `XYz`.
pub fn to_snake_case(name: &str) -> String {
    let mut out = String::with_capacity(name.len() + 4);
    let mut lowering = false;
    let mut prev_lower = false;
    for c in name.chars() {
        if c.is_ascii_uppercase() {
            if prev_lower {
                out.push('_');
                lowering = true;
            }
            out.push(if lowering { c.to_ascii_lowercase() } else { c });
            prev_lower = false;
        } else {
            lowering = false;
            prev_lower = c.is_ascii_lowercase();
            out.push(c);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every pair here was printed by Mitsuba 3.9 loading a version 0.6.0 file.
    #[test]
    fn snake_case_matches_mitsuba() {
        for (old, new) in [
            ("fooBARBaz1X", "foo_barbaz1X"),
            ("intIOR", "int_ior"),
            ("maxDepth", "max_depth"),
            ("a1B", "a1B"),
            ("XYz", "XYz"),
            ("already_snake", "already_snake"),
            ("uvScale", "uv_scale"),
            ("ABC", "ABC"),
            ("sampleCount", "sample_count"),
        ] {
            assert_eq!(to_snake_case(old), new, "{old}");
        }
    }

    #[test]
    fn substitution_takes_the_longest_name_and_reports_unknown_ones() {
        let params: HashMap<String, String> = [("d", "3"), ("dd", "4")]
            .into_iter()
            .map(|(a, b)| (a.to_string(), b.to_string()))
            .collect();
        assert_eq!(substitute("1$d", &params).unwrap(), "13");
        assert_eq!(substitute("$dd,$d", &params).unwrap(), "4,3");
        assert_eq!(substitute("a$ b$", &params).unwrap(), "a$ b$");
        assert_eq!(substitute("$x1", &params).unwrap_err(), "x1");
    }

    #[test]
    fn number_lists_accept_commas_and_spaces() {
        assert_eq!(floats("1, 2 3,4").unwrap(), vec![1.0, 2.0, 3.0, 4.0]);
        assert_eq!(scalar_or_vec3("0.5").unwrap(), [0.5; 3]);
        assert!(vec3("1 2").unwrap_err().contains("found 2"));
        assert_eq!(float("abc").unwrap_err(), "expected a float, found 'abc'");
        assert!(float("inf").is_err());
        assert!(integer("2.5").is_err());
        assert!(boolean("True").unwrap());
    }
}
