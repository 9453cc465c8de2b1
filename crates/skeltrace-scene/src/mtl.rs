//! Wavefront MTL material libraries: `newmtl`, `Kd`, `Ks`, `Ns`, `Ke`, `map_Kd`, `d`, `Ni`.
//!
//! Other statements (`Ka`, `illum`, `map_Bump`, ...) are ignored. Colours are given as
//! `r g b` or as one value `r` (grey), as the MTL format allows; `spectral` and `xyz`
//! colours are an error.

use crate::mesh::mesh_error;
use crate::obj::{floats, split_keyword};
use crate::SceneError;
use std::path::Path;

/// One `newmtl` block; fields are `None` when the statement is absent.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MtlMaterial {
    /// The name given to `newmtl` (what `usemtl` refers to).
    pub name: String,
    /// Diffuse reflectance `Kd`.
    pub kd: Option<[f32; 3]>,
    /// Specular reflectance `Ks`.
    pub ks: Option<[f32; 3]>,
    /// Specular (Phong) exponent `Ns`.
    pub ns: Option<f32>,
    /// Emitted radiance `Ke`.
    pub ke: Option<[f32; 3]>,
    /// Diffuse texture file name `map_Kd`, relative to the MTL file (options removed).
    pub map_kd: Option<String>,
    /// Opacity `d` (1 = opaque).
    pub d: Option<f32>,
    /// Index of refraction `Ni`.
    pub ni: Option<f32>,
}

/// Parses an MTL file; `path` names it in errors.
pub fn parse(bytes: &[u8], path: &Path) -> Result<Vec<MtlMaterial>, SceneError> {
    let text = String::from_utf8_lossy(bytes);
    let mut materials: Vec<MtlMaterial> = Vec::new();
    for (n, raw) in text.lines().enumerate() {
        let err = |message: String| mesh_error(path, Some((n + 1) as u32), message);
        let content = raw.split('#').next().unwrap_or("").trim();
        let Some((keyword, rest)) = split_keyword(content) else {
            continue;
        };
        if keyword == "newmtl" {
            if rest.is_empty() {
                return Err(err("newmtl needs a name".into()));
            }
            materials.push(MtlMaterial {
                name: rest.to_string(),
                ..MtlMaterial::default()
            });
            continue;
        }
        let known = ["Kd", "Ks", "Ke", "Ns", "d", "Ni", "map_Kd"];
        if !known.contains(&keyword) {
            continue;
        }
        let Some(m) = materials.last_mut() else {
            return Err(err(format!("'{keyword}' before any newmtl")));
        };
        match keyword {
            "Kd" => m.kd = Some(colour(rest).map_err(err)?),
            "Ks" => m.ks = Some(colour(rest).map_err(err)?),
            "Ke" => m.ke = Some(colour(rest).map_err(err)?),
            "Ns" => m.ns = Some(floats::<1>(rest, 1).map_err(err)?[0]),
            "d" => m.d = Some(floats::<1>(rest, 1).map_err(err)?[0]),
            "Ni" => m.ni = Some(floats::<1>(rest, 1).map_err(err)?[0]),
            _ => m.map_kd = Some(texture_name(rest).map_err(err)?),
        }
    }
    Ok(materials)
}

/// `r [g b]`: one value is grey.
fn colour(rest: &str) -> Result<[f32; 3], String> {
    if rest.starts_with("spectral") || rest.starts_with("xyz") {
        return Err(format!("only RGB colours are supported, found '{rest}'"));
    }
    let count = rest.split_whitespace().count();
    match count {
        1 => Ok([floats::<1>(rest, 1)?[0]; 3]),
        3 => floats::<3>(rest, 3),
        _ => Err(format!("expected 1 or 3 numbers, found {count}")),
    }
}

/// The file name of a `map_*` statement: what follows the options (`-o u v w`, `-bm 1`,
/// `-clamp on`, ...), which are skipped with their numeric or on/off arguments.
fn texture_name(rest: &str) -> Result<String, String> {
    let mut tail = rest;
    while tail.starts_with('-') {
        let (_, after) = tail.split_once(char::is_whitespace).unwrap_or((tail, ""));
        tail = after.trim_start();
        while let Some(word) = tail.split_whitespace().next() {
            let is_arg = word.parse::<f32>().is_ok()
                || matches!(word, "on" | "off" | "r" | "g" | "b" | "m" | "l" | "z");
            let is_last = tail.len() == word.len();
            if !is_arg || is_last {
                break;
            }
            tail = tail[word.len()..].trim_start();
        }
    }
    match tail.trim() {
        "" => Err("expected a texture file name".into()),
        name => Ok(name.to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mtl(text: &str) -> Result<Vec<MtlMaterial>, SceneError> {
        parse(text.as_bytes(), Path::new("m.mtl"))
    }

    #[test]
    fn reads_the_supported_statements() {
        let m = mtl(
            "newmtl a\nKd 0.1 0.2 0.3\nKs 0.5\nNs 10\nKe 1 2 3\nd 0.5\nNi 1.5\nillum 2\n\
                     map_Kd -s 1 1 1 -clamp on tex/wood grain.png\nnewmtl b\n",
        )
        .unwrap();
        assert_eq!(m.len(), 2);
        assert_eq!(
            m[0],
            MtlMaterial {
                name: "a".into(),
                kd: Some([0.1, 0.2, 0.3]),
                ks: Some([0.5; 3]),
                ns: Some(10.0),
                ke: Some([1.0, 2.0, 3.0]),
                map_kd: Some("tex/wood grain.png".into()),
                d: Some(0.5),
                ni: Some(1.5),
            }
        );
        assert_eq!(
            m[1],
            MtlMaterial {
                name: "b".into(),
                ..Default::default()
            }
        );
        assert_eq!(texture_name("-bm 0.5 7.png").unwrap(), "7.png");
    }

    #[test]
    fn errors_name_the_line() {
        for (text, expected) in [
            ("Kd 1 1 1\n", "m.mtl:1: 'Kd' before any newmtl"),
            (
                "newmtl a\nKd 1 x 1\n",
                "m.mtl:2: expected a number, found 'x'",
            ),
            ("newmtl a\n\nKd 1 1\n", "m.mtl:3: expected 1 or 3 numbers"),
            ("newmtl a\nKd spectral a.spd\n", "m.mtl:2: only RGB"),
            ("newmtl\n", "m.mtl:1: newmtl needs a name"),
        ] {
            let e = mtl(text).unwrap_err().to_string();
            assert!(e.starts_with(expected), "{e} / {expected}");
        }
    }
}
