//! Files written whole or not at all: through a temporary file beside the target and
//! a rename, so that a failed or interrupted write leaves no file that looks complete.
//! Below every layer that writes (`output`, `propagation`'s cache, the commands).

use std::io::Write;
use std::path::Path;

/// Write `bytes` to `dir/name` through `dir/.name.tmp` and a rename.
pub fn write_atomic(dir: &Path, name: &str, bytes: &[u8]) -> std::io::Result<()> {
    let tmp = dir.join(format!(".{name}.tmp"));
    {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all().ok();
    }
    std::fs::rename(&tmp, dir.join(name))
}
