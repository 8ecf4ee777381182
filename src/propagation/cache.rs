//! The cache of what the ground model solves for a run (the receivers' transfer
//! functions, the tunnel foundation's fit): one JSON file an entry, named by a hash of
//! its key and holding the key itself, which is compared on reading; written whole or
//! not at all (`files::write_atomic`).

use std::path::{Path, PathBuf};

use serde::{de::DeserializeOwned, Deserialize, Serialize};

use super::GroundRunError;

/// FNV-1a, 64 bits: the cache file's name (the key itself is stored and compared).
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// The cache's folder: `dir` if given, else $TRACKDYN_CACHE_DIR, $XDG_CACHE_HOME/trackdyn,
/// ~/.cache/trackdyn, or `.trackdyn-cache` here.
pub fn cache_dir(dir: Option<&Path>) -> PathBuf {
    if let Some(d) = dir {
        return d.to_path_buf();
    }
    let env = |k: &str| {
        std::env::var_os(k)
            .filter(|v| !v.is_empty())
            .map(PathBuf::from)
    };
    env("TRACKDYN_CACHE_DIR")
        .or_else(|| env("XDG_CACHE_HOME").map(|p| p.join("trackdyn")))
        .or_else(|| env("HOME").map(|p| p.join(".cache/trackdyn")))
        .unwrap_or_else(|| PathBuf::from(".trackdyn-cache"))
}

/// The file in `dir` of an entry `{prefix}-{hash of key}.json`.
pub fn file(dir: &Path, prefix: &str, key: &str) -> PathBuf {
    dir.join(format!("{prefix}-{:016x}.json", fnv1a(key.as_bytes())))
}

#[derive(Serialize)]
struct EntryOut<'a, T> {
    key: &'a str,
    value: &'a T,
}

#[derive(Deserialize)]
struct EntryIn<T> {
    key: String,
    value: T,
}

/// The value cached at `path` under `key`; None if there is none, it cannot be read,
/// or its key is another's.
pub fn read<T: DeserializeOwned>(path: &Path, key: &str) -> Option<T> {
    let text = std::fs::read_to_string(path).ok()?;
    let e: EntryIn<T> = serde_json::from_str(&text).ok()?;
    (e.key == key).then_some(e.value)
}

/// Cache `value` at `path` under `key`, and return it as a later run will read it
/// back (through JSON: the first run and the later ones use the same numbers).
pub fn write<T: Serialize + DeserializeOwned>(
    path: &Path,
    key: &str,
    value: &T,
) -> Result<T, GroundRunError> {
    let dir = path.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir)
        .map_err(|e| GroundRunError::Io(format!("error: {}: {e}", dir.display())))?;
    let text = serde_json::to_string(&EntryOut { key, value }).expect("a cache entry serialises");
    let name = path
        .file_name()
        .and_then(|n| n.to_str())
        .expect("a cache file has a name");
    crate::files::write_atomic(dir, name, text.as_bytes())
        .map_err(|e| GroundRunError::Io(format!("error: {}: {e}", path.display())))?;
    Ok(serde_json::from_str::<EntryIn<T>>(&text)
        .expect("written just now")
        .value)
}
