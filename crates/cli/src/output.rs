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

impl Drop for Staging {
    fn drop(&mut self) {
        if !self.committed {
            fs::remove_dir_all(&self.dir).ok();
        }
    }
}
