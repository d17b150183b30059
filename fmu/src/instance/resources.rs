//! Where an instance's resources are: the resource location URI and resources/start.toml,
//! which every FMU of this library has (design §10.1).

use std::path::{Path, PathBuf};

/// Parses an FMI resource location (`file:///path`, `file:/path`, `file://localhost/path`).
pub fn resource_path(uri: &str) -> Option<PathBuf> {
    let rest = uri.strip_prefix("file:")?;
    let path = if let Some(r) = rest.strip_prefix("//") {
        // authority: empty or localhost
        let slash = r.find('/')?;
        let host = &r[..slash];
        if !(host.is_empty() || host.eq_ignore_ascii_case("localhost")) {
            return None;
        }
        &r[slash..]
    } else {
        rest
    };
    let bytes = path.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = std::str::from_utf8(bytes.get(i + 1..i + 3)?).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    let s = String::from_utf8(out).ok()?;
    Some(PathBuf::from(s))
}

/// Reads `start.toml` from a resource directory, with its path. Every FMU of this library has
/// one (design §10.1), so a missing or unreadable file is an error naming the path.
pub fn read_start(dir: &Path) -> Result<(String, PathBuf), String> {
    let path = dir.join("start.toml");
    match std::fs::read_to_string(&path) {
        Ok(text) => Ok((text, path)),
        Err(e) => Err(format!(
            "cannot read {}: {e} (the FMU's start values; is fmuResourceLocation the resources directory of the unpacked FMU?)",
            path.display()
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resource_uris() {
        assert_eq!(
            resource_path("file:///tmp/a%20b/resources"),
            Some(PathBuf::from("/tmp/a b/resources"))
        );
        assert_eq!(resource_path("file:/tmp/x"), Some(PathBuf::from("/tmp/x")));
        assert_eq!(
            resource_path("file://localhost/tmp/x"),
            Some(PathBuf::from("/tmp/x"))
        );
        assert_eq!(resource_path("http://host/x"), None);
        assert_eq!(resource_path("file://otherhost/x"), None);
        assert_eq!(resource_path("file:///bad%2"), None);
    }
}
