//! Resolving file references (glTF buffer URIs, `file` surfaces) safely.
//!
//! A scene file must not make the renderer read arbitrary files: by default a
//! reference is accepted only when it is a relative path that stays inside the
//! folder of the file that names it (judged lexically: `a/../b.bpt` is fine,
//! `../b.bpt` is not; symbolic links are not followed or checked). Absolute
//! paths and paths leaving the folder need [`LoadOptions::allow_external_files`].
//! URLs (`http:`, `file:` …) are never fetched.
//!
//! [`LoadOptions::allow_external_files`]: super::LoadOptions::allow_external_files

use std::path::{Path, PathBuf};

/// Why a reference was refused, and whether
/// `LoadOptions::allow_external_files` would have allowed it.
pub(crate) struct Refused {
    pub why: String,
    pub allowable: bool,
}

/// The path `uri` names, relative to `base_dir`, or why it is refused.
pub(crate) fn resolve(
    base_dir: &Path,
    uri: &str,
    allow_external: bool,
) -> Result<PathBuf, Refused> {
    if uri.is_empty() {
        return Err(Refused {
            why: "the URI is empty".into(),
            allowable: false,
        });
    }
    if has_scheme(uri) {
        return Err(Refused {
            why: "URLs are not fetched; name a file by a relative path".into(),
            allowable: false,
        });
    }
    let decoded = percent_decode(uri).ok_or_else(|| Refused {
        why: "malformed percent-encoding".into(),
        allowable: false,
    })?;
    // Backslashes count as separators too, so `..\x` cannot sneak past.
    let is_absolute = decoded.starts_with('/') || decoded.starts_with('\\');
    if is_absolute {
        if allow_external {
            return Ok(PathBuf::from(decoded));
        }
        return Err(Refused {
            why: "absolute paths are not allowed".into(),
            allowable: true,
        });
    }
    let mut depth: usize = 0;
    let mut escapes = false;
    for part in decoded.split(['/', '\\']) {
        match part {
            "" | "." => {}
            ".." => {
                if depth == 0 {
                    escapes = true;
                } else {
                    depth -= 1;
                }
            }
            _ => depth += 1,
        }
    }
    if escapes && !allow_external {
        return Err(Refused {
            why: "the path leaves the scene's folder".into(),
            allowable: true,
        });
    }
    Ok(base_dir.join(decoded))
}

/// Whether `uri` starts with a URI scheme (`http:`, `data:`, `file:`…).
/// A single letter before the colon is a scheme too (no drive letters here).
fn has_scheme(uri: &str) -> bool {
    let Some(colon) = uri.find(':') else {
        return false;
    };
    let scheme = &uri[..colon];
    let mut chars = scheme.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic())
        && chars.all(|c| c.is_ascii_alphanumeric() || matches!(c, '+' | '-' | '.'))
}

/// `%XX` escapes decoded (glTF URIs are RFC 3986 references); `None` when an
/// escape is malformed or the result is not UTF-8.
fn percent_decode(s: &str) -> Option<String> {
    if !s.contains('%') {
        return Some(s.to_string());
    }
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            let hex = s.get(i + 1..i + 3)?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ok(uri: &str, allow: bool) -> bool {
        resolve(Path::new("dir"), uri, allow).is_ok()
    }

    #[test]
    fn relative_inside_is_accepted() {
        assert_eq!(
            resolve(Path::new("dir"), "sub/t.bpt", false).ok(),
            Some(PathBuf::from("dir/sub/t.bpt"))
        );
        assert!(ok("a/../t.bpt", false));
        assert!(ok("./t%20x.bpt", false));
    }

    #[test]
    fn escaping_absolute_and_urls_are_refused() {
        for uri in [
            "../x.bpt",
            "a/../../x.bpt",
            "%2e%2e/x.bpt",
            "..\\x.bpt",
            "/etc/passwd",
        ] {
            assert!(!ok(uri, false), "{uri}");
            assert!(ok(uri, true), "{uri} with permission");
        }
        for uri in [
            "http://example.com/x.bpt",
            "file:///etc/passwd",
            "data:,1",
            "C:x",
            "",
        ] {
            assert!(!ok(uri, false), "{uri}");
            assert!(!ok(uri, true), "{uri} is never fetched");
        }
        assert!(!ok("%zz", true));
    }
}
