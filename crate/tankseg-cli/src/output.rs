//! Output files written whole or not at all, and never over an input. Each is checked and created
//! under a temporary name in its folder before the work starts (so a missing or read-only folder,
//! or an output naming the scan, is said before minutes of segmenting, not after), filled, then
//! renamed over its name; if anything fails on the way the temporary file is removed and whatever
//! was under the name before stays as it was. A device, FIFO or socket (`/dev/null`,
//! `/dev/stdout`) is written straight to: a file renamed over it would replace it (as root,
//! `--report /dev/null` once turned the machine's /dev/null into a regular file).

use crate::failure::Failure;
use std::fs::File;
use std::path::{Path, PathBuf};

pub struct Output {
    path: PathBuf,
    /// The temporary file renamed over `path` once written; `None` for a special file.
    tmp: Option<PathBuf>,
    file: Option<File>,
    done: bool,
}

impl Output {
    /// Checks `path` against the command's `inputs` and the `other` outputs it writes, and
    /// creates its temporary file.
    pub fn create(path: &Path, inputs: &[&Path], others: &[&Path]) -> Result<Output, Failure> {
        let shown = path.display();
        for input in inputs {
            if same_file(path, input) {
                return Err(Failure::Output(format!(
                    "{shown} is the input scan: an output must not be written over it; choose \
                     another name"
                )));
            }
        }
        let special = special_file(path);
        for other in others {
            if same_file(path, other) && !special {
                return Err(Failure::Output(format!(
                    "{shown} is named for two outputs (report and labels must differ)"
                )));
            }
        }
        if path.is_dir() {
            return Err(Failure::Output(format!(
                "{shown} is a folder, not a file name"
            )));
        }
        let name = path
            .file_name()
            .ok_or_else(|| Failure::Output(format!("{shown} names no file")))?;
        let folder = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        if !folder.is_dir() {
            return Err(Failure::Output(format!(
                "cannot write {shown}: the folder {} does not exist",
                folder.display()
            )));
        }
        if special {
            let file = std::fs::OpenOptions::new()
                .write(true)
                .open(path)
                .map_err(|e| Failure::writing(path, e))?;
            return Ok(Output {
                path: path.to_path_buf(),
                tmp: None,
                file: Some(file),
                done: false,
            });
        }
        let tmp = folder.join(format!(
            ".{}.tankseg-{}.part",
            name.to_string_lossy(),
            std::process::id()
        ));
        let file = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .create_new(true)
            .open(&tmp)
            .map_err(|e| Failure::writing(path, e))?;
        Ok(Output {
            path: path.to_path_buf(),
            tmp: Some(tmp),
            file: Some(file),
            done: false,
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Fills the file with `write`, then gives it its name.
    pub fn write<T, E: std::fmt::Display>(
        mut self,
        write: impl FnOnce(File) -> Result<T, E>,
    ) -> Result<T, Failure> {
        let file = self.file.take().expect("written once");
        let out = write(file).map_err(|e| Failure::writing(&self.path, e))?;
        if let Some(tmp) = &self.tmp {
            std::fs::rename(tmp, &self.path).map_err(|e| Failure::writing(&self.path, e))?;
        }
        self.done = true;
        Ok(out)
    }

    /// [`Output::write`] of bytes.
    pub fn write_bytes(self, bytes: &[u8]) -> Result<(), Failure> {
        self.write(|mut f| std::io::Write::write_all(&mut f, bytes))
    }

    /// [`Output::write`] through a buffer.
    pub fn write_buffered(
        self,
        write: impl FnOnce(&mut dyn std::io::Write) -> std::io::Result<()>,
    ) -> Result<(), Failure> {
        self.write(|f| {
            let mut w = std::io::BufWriter::with_capacity(1 << 20, f);
            write(&mut w)?;
            std::io::Write::flush(&mut w)
        })
    }
}

impl Drop for Output {
    fn drop(&mut self) {
        if !self.done {
            self.file.take();
            if let Some(tmp) = &self.tmp {
                let _ = std::fs::remove_file(tmp);
            }
        }
    }
}

/// Whether `path` is a device, FIFO or socket: something that is not replaced by a file.
fn special_file(path: &Path) -> bool {
    std::fs::metadata(path).is_ok_and(|m| !m.is_file() && !m.is_dir())
}

/// Whether two paths name the same file: the same file on disk where both exist (links
/// included), else the same place once the folder is resolved.
fn same_file(a: &Path, b: &Path) -> bool {
    #[cfg(unix)]
    if let (Ok(ma), Ok(mb)) = (std::fs::metadata(a), std::fs::metadata(b)) {
        use std::os::unix::fs::MetadataExt;
        return ma.dev() == mb.dev() && ma.ino() == mb.ino();
    }
    resolved(a) == resolved(b)
}

/// `path` with its folder made absolute and links in it resolved (the file itself may not exist).
fn resolved(path: &Path) -> Option<PathBuf> {
    if let Ok(p) = path.canonicalize() {
        return Some(p);
    }
    let folder = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    Some(folder.canonicalize().ok()?.join(path.file_name()?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_output_is_whole_or_absent_and_never_an_input() {
        let dir = tempfile::tempdir().unwrap();
        let scan = dir.path().join("scan.ply");
        std::fs::write(&scan, b"scan").unwrap();
        // Over the input, by any spelling of its name.
        let spelled = dir.path().join(".").join("scan.ply");
        assert!(Output::create(&spelled, &[&scan], &[]).is_err());
        // The same name for two outputs.
        let report = dir.path().join("r.json");
        assert!(Output::create(&report, &[&scan], &[&dir.path().join("./r.json")]).is_err());
        // A folder that does not exist: said before any work.
        let e = Output::create(&dir.path().join("no/r.json"), &[], &[])
            .err()
            .unwrap();
        assert!(e.message().contains("does not exist"), "{}", e.message());
        // A failed write leaves what was there, and no temporary file.
        std::fs::write(&report, b"old").unwrap();
        let out = Output::create(&report, &[&scan], &[]).unwrap();
        let e = out.write(|_| Err::<(), _>("disk full")).err().unwrap();
        assert_eq!(e.code(), 3);
        assert_eq!(std::fs::read(&report).unwrap(), b"old");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
        // A good one replaces it.
        Output::create(&report, &[&scan], &[])
            .unwrap()
            .write_bytes(b"new")
            .unwrap();
        assert_eq!(std::fs::read(&report).unwrap(), b"new");
        assert_eq!(std::fs::read(&scan).unwrap(), b"scan");
    }

    /// `--report /dev/null` (and both outputs there) writes to the device and leaves it one.
    #[cfg(unix)]
    #[test]
    fn a_device_is_written_to_not_replaced() {
        use std::os::unix::fs::FileTypeExt;
        let null = Path::new("/dev/null");
        let out = Output::create(null, &[], &[null]).unwrap();
        out.write_bytes(b"report").unwrap();
        let kind = std::fs::metadata(null).unwrap().file_type();
        assert!(kind.is_char_device(), "/dev/null is no longer a device");
        let left = std::fs::read_dir("/dev").unwrap().flatten().any(|e| {
            e.file_name()
                .to_string_lossy()
                .starts_with(".null.tankseg-")
        });
        assert!(!left, "a temporary file was left in /dev");
    }
}
