//! Output directories that receive files only when everything is written.

use anyhow::{Context, Result};
use std::fs;
use std::path::{Path, PathBuf};

/// A staging folder inside the destination; [`Staging::commit`] moves its files into place.
/// Dropped without commit, it removes itself, so a failed or interrupted command leaves no
/// partial result beside earlier ones.
pub struct Staging {
    dest: PathBuf,
    dir: PathBuf,
    committed: bool,
}

impl Staging {
    /// A fresh staging folder for `dest` (created if needed).
    pub fn new(dest: &Path) -> Result<Self> {
        fs::create_dir_all(dest)
            .with_context(|| format!("cannot create output folder {}", dest.display()))?;
        remove_stale(dest);
        let dir = dest.join(format!(".impadm-staging-{}", std::process::id()));
        if dir.exists() {
            fs::remove_dir_all(&dir).ok();
        }
        fs::create_dir(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
        Ok(Self {
            dest: dest.to_path_buf(),
            dir,
            committed: false,
        })
    }

    /// The staging folder itself.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Where to write the staged file `name`.
    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// Writes `contents` to the staged file `name`.
    pub fn write(&self, name: &str, contents: impl AsRef<[u8]>) -> Result<()> {
        let p = self.path(name);
        fs::write(&p, contents).with_context(|| format!("cannot write {}", p.display()))
    }

    /// Moves every staged file into the destination, replacing files of the same name.
    pub fn commit(mut self) -> Result<PathBuf> {
        for entry in fs::read_dir(&self.dir)? {
            let entry = entry?;
            let to = self.dest.join(entry.file_name());
            if to.is_dir() {
                fs::remove_dir_all(&to).ok();
            }
            fs::rename(entry.path(), &to)
                .with_context(|| format!("cannot move result into {}", to.display()))?;
        }
        fs::remove_dir(&self.dir).ok();
        self.committed = true;
        Ok(self.dest.clone())
    }
}

/// Removes staging folders left in `dest` by processes that no longer run (a command killed
/// before it could clean up). Only where `/proc` tells which processes run (Linux).
fn remove_stale(dest: &Path) {
    let proc = Path::new("/proc");
    if !proc.join("self").exists() {
        return;
    }
    let Ok(entries) = fs::read_dir(dest) else {
        return;
    };
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(pid) = name
            .to_str()
            .and_then(|n| n.strip_prefix(".impadm-staging-"))
            .and_then(|p| p.parse::<u32>().ok())
        else {
            continue;
        };
        if !proc.join(pid.to_string()).exists() {
            fs::remove_dir_all(entry.path()).ok();
        }
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if !self.committed {
            fs::remove_dir_all(&self.dir).ok();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    #[cfg(target_os = "linux")]
    fn staging_folders_of_dead_processes_are_removed_and_live_ones_kept() {
        let tmp = tempfile::tempdir().unwrap();
        // PID 4194304 is above Linux's pid_max limit, so no process has it.
        let dead = tmp.path().join(".impadm-staging-4194304");
        let live = tmp.path().join(format!(
            ".impadm-staging-{}",
            std::os::unix::process::parent_id()
        ));
        fs::create_dir_all(&dead).unwrap();
        fs::create_dir_all(&live).unwrap();
        let s = Staging::new(tmp.path()).unwrap();
        assert!(!dead.exists(), "the dead process's folder is still there");
        assert!(live.exists(), "a running process's folder was removed");
        drop(s);
    }
}
