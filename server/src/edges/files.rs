//! Files are written under a temporary name and renamed when complete, so that a crash
//! never leaves a half file under a real name.

use std::io::Write;
use std::path::Path;

use crate::HandwheelError;

/// Write `bytes` to `path` atomically (same directory, `.NAME.tmp`, then rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), HandwheelError> {
    let dir = path.parent().unwrap_or_else(|| Path::new("."));
    let name = path
        .file_name()
        .ok_or_else(|| HandwheelError::Io(format!("{} is not a file path", path.display())))?;
    let tmp = dir.join(format!(".{}.tmp", name.to_string_lossy()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(HandwheelError::Io(format!("{}: {e}", path.display())));
    }
    Ok(())
}
