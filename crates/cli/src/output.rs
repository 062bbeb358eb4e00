//! Output folders and files: an advisory lock per output, whole-folder replacement, and
//! atomic file writes.
//!
//! Every command that writes a folder (simulate, sweep, stability, reproduce, train) goes
//! through [`Staging`]:
//!
//! 1. [`lock`] takes an advisory lock on the target (the lock file `.<name>.impadm-lock` beside
//!    it, removed again when the command ends), so a second impadm run into the same folder is
//!    refused instead of mixing its files with the first's. Under the lock it tidies what a
//!    killed run left beside the target, and puts back an earlier result that a kill in the
//!    middle of a replacement had moved aside.
//! 2. The target is inspected: absent, empty, or impadm's output (it holds the marker
//!    [`MARKER`], which lists every file impadm wrote there, or — written by an impadm before
//!    the marker — only files impadm writes) may be replaced; anything else is refused, naming
//!    the first entry impadm did not write, and nothing is deleted.
//! 3. The command writes into the staging folder `.<name>.impadm-staging-<pid>` beside the
//!    target.
//! 4. [`Staging::commit`] writes the marker, moves the old folder aside, moves the staging
//!    folder in, and removes the old one: the target holds the old output or the new one as a
//!    whole, never a mix, and nothing of an earlier run survives beside the new files.

use anyhow::{Context, Result, anyhow, bail};
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;
use std::ffi::OsString;
use std::fs::{self, File, OpenOptions};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

/// The marker file in every output folder impadm writes.
pub const MARKER: &str = ".impadm-output";

/// The marker's format name and version.
const MARKER_FORMAT: &str = "impadm-output";
const MARKER_VERSION: u32 = 1;

/// Suffixes of the hidden names impadm uses beside or inside a target.
const LOCK: &str = "impadm-lock";
const STAGING: &str = "impadm-staging-";
const OLD: &str = "impadm-old-";
const TMP: &str = "impadm-tmp-";

/// `.impadm-output`: what wrote the folder, and every file and folder it wrote (relative,
/// `/`-separated; folders end in `/`).
#[derive(Serialize, Deserialize)]
struct Marker {
    format: String,
    version: u32,
    command: String,
    impadm_version: String,
    files: Vec<String>,
}

/// The parent folder and the file name of `target`, resolving `.`, `..` and a symbolic link
/// so the lock and the staging folder sit beside the real target.
fn split(target: &Path) -> Result<(PathBuf, OsString)> {
    let is_link = fs::symlink_metadata(target).is_ok_and(|m| m.file_type().is_symlink());
    let named = target.file_name().is_some() && !target.ends_with("..");
    let resolved = if is_link || !named {
        fs::canonicalize(target)
            .with_context(|| format!("cannot use {} as an output", target.display()))?
    } else {
        target.to_path_buf()
    };
    let name = resolved
        .file_name()
        .ok_or_else(|| {
            anyhow!(
                "cannot use {} as an output: name a folder",
                target.display()
            )
        })?
        .to_os_string();
    let parent = match resolved.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    Ok((parent, name))
}

/// A hidden sibling of `name`: `.<name>.<suffix>`.
fn sibling(parent: &Path, name: &OsString, suffix: &str) -> PathBuf {
    let mut s = OsString::from(".");
    s.push(name);
    s.push(".");
    s.push(suffix);
    parent.join(s)
}

/// A key that is equal for two paths naming the same output (the parent folder resolved).
pub fn target_key(target: &Path) -> PathBuf {
    match split(target) {
        Ok((parent, name)) => {
            let parent = fs::canonicalize(&parent)
                .or_else(|_| std::path::absolute(&parent))
                .unwrap_or(parent);
            parent.join(name)
        }
        Err(_) => target.to_path_buf(),
    }
}

/// An advisory lock on an output (a folder or a file), held until dropped.
pub struct OutputLock {
    /// The lock file; `None` where the file system has no locks.
    file: Option<File>,
    path: PathBuf,
}

impl Drop for OutputLock {
    fn drop(&mut self) {
        // Removed while still locked, so a run that opens it meanwhile sees it went away
        // (see `same_file`) and locks a new one.
        if self.file.is_some() {
            fs::remove_file(&self.path).ok();
        }
    }
}

#[cfg(unix)]
fn same_file(file: &File, path: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (file.metadata(), fs::metadata(path)) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

#[cfg(not(unix))]
fn same_file(_: &File, path: &Path) -> bool {
    path.exists()
}

/// Locks the output `target` for this process, refusing if another impadm run holds it.
/// Creates the parent folder. Under the lock, removes what killed runs left beside the target
/// and puts back an earlier output that a killed replacement had moved aside.
pub fn lock(target: &Path) -> Result<OutputLock> {
    let (parent, name) = split(target)?;
    fs::create_dir_all(&parent)
        .with_context(|| format!("cannot create folder {}", parent.display()))?;
    let path = sibling(&parent, &name, LOCK);
    for _ in 0..100 {
        let mut file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .with_context(|| {
                format!(
                    "cannot lock {}: cannot create {}",
                    target.display(),
                    path.display()
                )
            })?;
        match file.try_lock() {
            Ok(()) => {}
            Err(fs::TryLockError::WouldBlock) => {
                let mut holder = String::new();
                file.read_to_string(&mut holder).ok();
                let who = holder
                    .trim()
                    .parse::<u32>()
                    .map_or_else(|_| String::new(), |pid| format!(" (process {pid})"));
                bail!(
                    "{} is in use by another impadm run{who}: wait for it to finish, or choose another --out",
                    target.display()
                );
            }
            Err(fs::TryLockError::Error(e)) if e.kind() == std::io::ErrorKind::Unsupported => {
                // A file system without locks: go on unprotected rather than not at all (and
                // leave what may be another run's working files alone).
                drop(file);
                fs::remove_file(&path).ok();
                return Ok(OutputLock { file: None, path });
            }
            Err(fs::TryLockError::Error(e)) => {
                return Err(e).with_context(|| format!("cannot lock {}", path.display()));
            }
        }
        if !same_file(&file, &path) {
            continue; // its last holder removed it just before we locked it
        }
        file.set_len(0).ok();
        write!(file, "{}", std::process::id()).ok();
        tidy(&parent, &name)?;
        return Ok(OutputLock {
            file: Some(file),
            path,
        });
    }
    bail!(
        "cannot lock {}: {} keeps changing",
        target.display(),
        path.display()
    )
}

/// Under the lock on `parent/name`: every staging, moved-aside or temporary sibling of it was
/// left by a run that is gone. An old output moved aside comes back if the target is missing
/// (the run was killed between its two renames); the rest is removed.
fn tidy(parent: &Path, name: &OsString) -> Result<()> {
    let target = parent.join(name);
    let Ok(entries) = fs::read_dir(parent) else {
        return Ok(());
    };
    let prefix = {
        let mut s = OsString::from(".");
        s.push(name);
        s.push(".");
        s.to_string_lossy().into_owned()
    };
    let mut leftovers: Vec<(PathBuf, bool)> = entries
        .flatten()
        .filter_map(|e| {
            let n = e.file_name().to_string_lossy().into_owned();
            let rest = n.strip_prefix(&prefix)?;
            let old = rest.starts_with(OLD);
            (old || rest.starts_with(STAGING) || rest.starts_with(TMP)).then(|| (e.path(), old))
        })
        .collect();
    leftovers.sort();
    for (path, old) in leftovers {
        if old && fs::symlink_metadata(&target).is_err() {
            fs::rename(&path, &target).with_context(|| {
                format!(
                    "cannot put back {} (moved aside by a run that was killed) as {}",
                    path.display(),
                    target.display()
                )
            })?;
        } else if path.is_dir() {
            fs::remove_dir_all(&path).ok();
        } else {
            fs::remove_file(&path).ok();
        }
    }
    Ok(())
}

/// What an existing target is.
enum Existing {
    Absent,
    Empty,
    /// impadm's output: the command that wrote it (if the marker says) and its files.
    Impadm {
        command: Option<String>,
        files: usize,
    },
}

/// Whether a file name is one of impadm's hidden working names.
fn is_leftover(name: &str) -> bool {
    name.ends_with(LOCK) || name.contains(STAGING) || name.contains(OLD) || name.contains(TMP)
}

/// Every entry under `root`, relative and `/`-separated, folders ending in `/`, parents first.
fn walk(root: &Path) -> Result<Vec<String>> {
    fn go(dir: &Path, rel: &str, out: &mut Vec<String>) -> Result<()> {
        let mut entries: Vec<_> = fs::read_dir(dir)
            .with_context(|| format!("cannot read {}", dir.display()))?
            .collect::<std::io::Result<_>>()
            .with_context(|| format!("cannot read {}", dir.display()))?;
        entries.sort_by_key(fs::DirEntry::file_name);
        for e in entries {
            let name = format!("{rel}{}", e.file_name().to_string_lossy());
            if e.file_type()?.is_dir() {
                out.push(format!("{name}/"));
                go(&e.path(), &format!("{name}/"), out)?;
            } else {
                out.push(name);
            }
        }
        Ok(())
    }
    let mut out = Vec::new();
    go(root, "", &mut out)?;
    Ok(out)
}

/// The files impadm writes into an output folder, for folders an impadm before the marker
/// wrote (simulate, sweep, stability, train, reproduce).
const KNOWN_FILES: &[&str] = &[
    "scenario.resolved.toml",
    "trace.csv",
    "summary.json",
    "error.png",
    "error.svg",
    "joints.png",
    "joints.svg",
    "points.csv",
    "optimal.csv",
    "cost_map.png",
    "cost_map.svg",
    "optimal_duty.png",
    "optimal_duty.svg",
    "stability.resolved.toml",
    "rho.csv",
    "max_stable_duty.png",
    "max_stable_duty.svg",
    "config.resolved.toml",
    "log.csv",
    "checkpoint.json",
    "weights.json",
    "evaluation.json",
    "convergence.png",
    "convergence.svg",
    "checkpoint.json.tmp",
    "config.resolved.toml.tmp",
    "log.csv.tmp",
    "weights.json.tmp",
    "evaluation.json.tmp",
    "index.html",
    "report.json",
];

/// The section folders of a report of `impadm reproduce`.
const REPORT_FOLDERS: [&str; 9] = [
    "fixed",
    "optimal",
    "trained",
    "varying",
    "robustness",
    "specialised",
    "profiles",
    "stability",
    "retrained",
];

fn known_file(name: &str) -> bool {
    KNOWN_FILES.contains(&name)
        || name
            .strip_prefix("rho_period")
            .and_then(|n| n.strip_suffix(".png").or_else(|| n.strip_suffix(".svg")))
            .is_some_and(|n| n.contains("ms_delay") && n.ends_with("ms"))
}

/// The message for a target that holds `entry`, which impadm did not write.
fn foreign(shown: &Path, entry: &str, marker: bool) -> anyhow::Error {
    let entry = shown.join(entry.trim_end_matches('/'));
    let what = if marker {
        format!(
            "{} holds {}, which impadm did not write",
            shown.display(),
            entry.display()
        )
    } else {
        format!(
            "{} is not an impadm output folder (it has no .impadm-output marker, and holds {})",
            shown.display(),
            entry.display()
        )
    };
    anyhow!(
        "{what}: impadm replaces its output folder as a whole, so move your files out of it or choose another --out"
    )
}

/// Inspects `target` (shown to the user as `shown`): refuses anything impadm may not replace.
fn inspect(target: &Path, shown: &Path) -> Result<Existing> {
    let meta = match fs::symlink_metadata(target) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Existing::Absent),
        Err(e) => return Err(e).with_context(|| format!("cannot read {}", shown.display())),
    };
    if !meta.is_dir() {
        bail!(
            "{} exists and is not a folder: move it away or choose another --out",
            shown.display()
        );
    }
    // The top level first: a large folder of the user's is refused without reading it all.
    let mut top: Vec<(String, bool)> = fs::read_dir(target)
        .with_context(|| format!("cannot read {}", shown.display()))?
        .map(|e| {
            let e = e?;
            Ok((
                e.file_name().to_string_lossy().into_owned(),
                e.file_type()?.is_dir(),
            ))
        })
        .collect::<std::io::Result<_>>()
        .with_context(|| format!("cannot read {}", shown.display()))?;
    if top.is_empty() {
        return Ok(Existing::Empty);
    }
    top.sort();
    let count = |entries: &[String]| entries.iter().filter(|e| !e.ends_with('/')).count();
    let marker_path = target.join(MARKER);
    if marker_path.is_file() {
        let text = fs::read_to_string(&marker_path)
            .with_context(|| format!("cannot read {}", marker_path.display()))?;
        let marker: Marker = serde_json::from_str(&text)
            .ok()
            .filter(|m: &Marker| m.format == MARKER_FORMAT)
            .ok_or_else(|| {
                anyhow!(
                    "{} is not impadm's marker, so {} is not replaced: move it away or choose another --out",
                    marker_path.display(),
                    shown.display()
                )
            })?;
        let listed: BTreeSet<&str> = marker.files.iter().map(String::as_str).collect();
        let entries = walk(target)?;
        for e in &entries {
            let name = e.trim_end_matches('/').rsplit('/').next().unwrap_or("");
            if e == MARKER || listed.contains(e.as_str()) || is_leftover(name) {
                continue;
            }
            return Err(foreign(shown, e, true));
        }
        return Ok(Existing::Impadm {
            command: Some(marker.command),
            files: count(&entries).saturating_sub(1),
        });
    }
    // No marker: an older impadm's output holds only files impadm writes, and says so.
    let report = target.join("index.html").is_file() && target.join("report.json").is_file();
    for (name, dir) in &top {
        let ok = if *dir {
            is_leftover(name) || (report && REPORT_FOLDERS.contains(&name.as_str()))
        } else {
            is_leftover(name) || known_file(name)
        };
        if !ok {
            return Err(foreign(shown, name, false));
        }
    }
    let signed = [
        "summary.json",
        "report.json",
        "checkpoint.json",
        "weights.json",
        "evaluation.json",
    ]
    .iter()
    .any(|f| fs::read_to_string(target.join(f)).is_ok_and(|t| t.contains("\"impadm_version\"")));
    let only_leftovers = top.iter().all(|(name, _)| is_leftover(name));
    if !signed && !only_leftovers {
        bail!(
            "{} is not an impadm output folder (it has no .impadm-output marker, and none of its files says impadm wrote it): move it away or choose another --out",
            shown.display()
        );
    }
    Ok(Existing::Impadm {
        command: None,
        files: count(&walk(target)?),
    })
}

/// A staging folder beside the destination; [`Staging::commit`] replaces the destination with
/// it as a whole. Dropped without commit, it removes itself, so a failed command leaves the
/// earlier output as it was. Holds the destination's lock from creation to the end of the
/// command.
pub struct Staging {
    /// The destination as the user named it (for messages).
    shown: PathBuf,
    parent: PathBuf,
    name: OsString,
    dir: PathBuf,
    command: &'static str,
    /// Files the command writes into the destination after the commit (train).
    expected: Vec<String>,
    lock: Option<OutputLock>,
    committed: bool,
    /// Test hook: stop the commit right after the old folder was moved aside, as a kill would.
    #[cfg(test)]
    kill_after_aside: bool,
}

/// A committed output folder.
pub struct Committed {
    /// The destination, as the user named it.
    pub dir: PathBuf,
    /// One line saying what the new output replaced (`None` if there was nothing).
    pub replaced: Option<String>,
    /// The destination's lock, released when this is dropped.
    pub lock: OutputLock,
}

impl Committed {
    /// Prints the `replaced …` line, if anything was replaced.
    pub fn announce(&self) {
        if let Some(line) = &self.replaced {
            println!("{line}");
        }
    }
}

impl Staging {
    /// Locks `dest`, checks that it may be replaced (absent, empty, or impadm's output), and
    /// creates a fresh staging folder beside it. `command` names the command in the marker.
    pub fn new(dest: &Path, command: &'static str) -> Result<Self> {
        let lock = lock(dest)?;
        let (parent, name) = split(dest)?;
        let target = parent.join(&name);
        if let (Ok(t), Ok(cwd)) = (
            fs::canonicalize(&target),
            std::env::current_dir().and_then(fs::canonicalize),
        ) && cwd.starts_with(&t)
        {
            bail!(
                "{} is the current folder or holds it, and impadm replaces its output folder as a whole: choose another --out",
                dest.display()
            );
        }
        inspect(&target, dest)?;
        let dir = sibling(&parent, &name, &format!("{STAGING}{}", std::process::id()));
        if dir.exists() {
            fs::remove_dir_all(&dir).ok();
        }
        fs::create_dir(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
        Ok(Self {
            shown: dest.to_path_buf(),
            parent,
            name,
            dir,
            command,
            expected: Vec::new(),
            lock: Some(lock),
            committed: false,
            #[cfg(test)]
            kill_after_aside: false,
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

    /// Declares files the command writes into the destination after the commit, so the marker
    /// lists them too.
    pub fn expect(&mut self, names: &[&str]) {
        self.expected.extend(names.iter().map(|n| (*n).to_string()));
    }

    /// Writes the marker and replaces the destination with the staging folder as a whole.
    pub fn commit(mut self) -> Result<Committed> {
        let mut files = walk(&self.dir)?;
        files.extend(self.expected.iter().cloned());
        files.sort();
        files.dedup();
        let marker = Marker {
            format: MARKER_FORMAT.into(),
            version: MARKER_VERSION,
            command: self.command.into(),
            impadm_version: env!("CARGO_PKG_VERSION").into(),
            files,
        };
        self.write(MARKER, serde_json::to_string_pretty(&marker)? + "\n")?;
        let target = self.parent.join(&self.name);
        // Under the lock nothing else of impadm's changes the target; the user might have.
        let existing = inspect(&target, &self.shown)?;
        let old = sibling(
            &self.parent,
            &self.name,
            &format!("{OLD}{}", std::process::id()),
        );
        if !matches!(existing, Existing::Absent) {
            fs::rename(&target, &old).with_context(|| {
                format!("cannot move the earlier {} aside", self.shown.display())
            })?;
        }
        #[cfg(test)]
        if self.kill_after_aside {
            self.committed = true; // a kill runs no clean-up
            bail!("killed");
        }
        if let Err(e) = fs::rename(&self.dir, &target) {
            if !matches!(existing, Existing::Absent) {
                fs::rename(&old, &target).ok();
            }
            return Err(e)
                .with_context(|| format!("cannot move result into {}", self.shown.display()));
        }
        self.committed = true;
        let replaced = match existing {
            Existing::Absent => None,
            Existing::Empty => {
                fs::remove_dir(&old).ok();
                None
            }
            Existing::Impadm { command, files } => {
                fs::remove_dir_all(&old).ok();
                let by = command.map_or_else(|| "impadm".to_string(), |c| format!("impadm {c}"));
                Some(format!(
                    "replaced the earlier output in {} ({by}, {files} file{})",
                    self.shown.display(),
                    if files == 1 { "" } else { "s" }
                ))
            }
        };
        Ok(Committed {
            dir: self.shown.clone(),
            replaced,
            lock: self.lock.take().expect("held until the commit"),
        })
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if !self.committed {
            fs::remove_dir_all(&self.dir).ok();
        }
    }
}

/// Writes `contents` to `path` through a temporary file in the same folder and a rename, so
/// a reader, a full disk or a kill leaves the old file or the new one, never half of one.
pub fn write_atomic(path: &Path, contents: impl AsRef<[u8]>) -> Result<()> {
    let (parent, name) = split(path)?;
    let tmp = sibling(&parent, &name, &format!("{TMP}{}", std::process::id()));
    let written = (|| -> std::io::Result<()> {
        let mut f = File::create(&tmp)?;
        f.write_all(contents.as_ref())?;
        f.sync_all()
    })();
    if let Err(e) = written {
        fs::remove_file(&tmp).ok();
        return Err(e).with_context(|| format!("cannot write {}", path.display()));
    }
    if let Err(e) = fs::rename(&tmp, path) {
        fs::remove_file(&tmp).ok();
        return Err(e).with_context(|| format!("cannot replace {}", path.display()));
    }
    Ok(())
}

/// Removes temporary files (`write_atomic`'s) in `dir` that a killed run left; call with the
/// folder's lock held.
pub fn remove_temporaries(dir: &Path) {
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        if e.file_name().to_string_lossy().contains(TMP) && e.path().is_file() {
            fs::remove_file(e.path()).ok();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    fn stage(dest: &Path, files: &[(&str, &str)]) -> Staging {
        let s = Staging::new(dest, "test").unwrap();
        for (n, t) in files {
            s.write(n, t).unwrap();
        }
        s
    }

    #[test]
    fn a_commit_replaces_the_whole_folder_and_says_so() {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("out");
        let c = stage(&out, &[("a.csv", "1"), ("joints.png", "old")])
            .commit()
            .unwrap();
        assert!(c.replaced.is_none(), "nothing was there");
        drop(c);
        let c = stage(&out, &[("a.csv", "2"), ("c.csv", "3")])
            .commit()
            .unwrap();
        assert_eq!(names(&out), vec![MARKER, "a.csv", "c.csv"]);
        assert_eq!(fs::read_to_string(out.join("a.csv")).unwrap(), "2");
        let line = c.replaced.clone().unwrap();
        assert!(
            line.contains(&out.display().to_string()) && line.contains("impadm test, 2 files"),
            "{line}"
        );
        drop(c);
        // Beside the target: only the target (no lock, staging or old folder left).
        assert_eq!(names(tmp.path()), vec!["out"]);
    }

    #[test]
    fn a_folder_impadm_did_not_write_is_refused_and_kept() {
        let tmp = tempfile::tempdir().unwrap();
        // The user's own folder, and a user's folder named like an output file.
        let mine = tmp.path().join("mine");
        fs::create_dir_all(mine.join("trace.csv")).unwrap();
        fs::write(mine.join("trace.csv/notes.txt"), "mine").unwrap();
        let e = Staging::new(&mine, "test").err().unwrap().to_string();
        assert!(
            e.contains(&mine.join("trace.csv").display().to_string())
                && e.contains("is not an impadm output folder")
                && e.contains("--out"),
            "{e}"
        );
        assert!(mine.join("trace.csv/notes.txt").is_file());
        // A file of the user's added to impadm's output.
        let out = tmp.path().join("out");
        drop(stage(&out, &[("a.csv", "1")]).commit().unwrap());
        fs::write(out.join("notes.txt"), "mine").unwrap();
        let e = Staging::new(&out, "test").err().unwrap().to_string();
        assert!(
            e.contains(&out.join("notes.txt").display().to_string()) && e.contains("did not write"),
            "{e}"
        );
        // A file where the folder would go.
        let file = tmp.path().join("file");
        fs::write(&file, "x").unwrap();
        let e = Staging::new(&file, "test").err().unwrap().to_string();
        assert!(e.contains("is not a folder"), "{e}");
        assert_eq!(names(tmp.path()), vec!["file", "mine", "out"]);
    }

    #[test]
    fn empty_folders_and_older_impadm_outputs_are_replaced() {
        let tmp = tempfile::tempdir().unwrap();
        let empty = tmp.path().join("empty");
        fs::create_dir(&empty).unwrap();
        let c = stage(&empty, &[("a.csv", "1")]).commit().unwrap();
        assert!(c.replaced.is_none());
        // An output an impadm before the marker wrote, with an old inner staging folder.
        let legacy = tmp.path().join("legacy");
        fs::create_dir_all(legacy.join(".impadm-staging-4194304")).unwrap();
        fs::write(
            legacy.join("summary.json"),
            "{\"impadm_version\": \"0.1.0\"}",
        )
        .unwrap();
        fs::write(legacy.join("points.csv"), "x").unwrap();
        let c = stage(&legacy, &[("a.csv", "1")]).commit().unwrap();
        assert!(c.replaced.unwrap().contains("(impadm, 2 files)"));
        assert_eq!(names(&legacy), vec![MARKER, "a.csv"]);
        // Known names but nothing that says impadm wrote them.
        let other = tmp.path().join("other");
        fs::create_dir(&other).unwrap();
        fs::write(other.join("summary.json"), "{}").unwrap();
        let e = Staging::new(&other, "test").err().unwrap().to_string();
        assert!(e.contains("is not an impadm output folder"), "{e}");
    }

    #[test]
    fn a_failed_command_leaves_the_earlier_output() {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("out");
        drop(stage(&out, &[("a.csv", "1")]).commit().unwrap());
        drop(stage(&out, &[("a.csv", "2")])); // no commit
        assert_eq!(fs::read_to_string(out.join("a.csv")).unwrap(), "1");
        assert_eq!(names(tmp.path()), vec!["out"]);
    }

    /// A kill between moving the old folder aside and moving the new one in: the next run puts
    /// the old output back whole before it does anything else.
    #[test]
    fn a_kill_inside_the_commit_leaves_the_old_output_whole() {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("out");
        drop(
            stage(&out, &[("a.csv", "1"), ("b.csv", "1")])
                .commit()
                .unwrap(),
        );
        let mut s = stage(&out, &[("a.csv", "2")]);
        s.kill_after_aside = true;
        assert!(s.commit().is_err());
        assert!(!out.exists(), "the hook stops between the renames");
        let s = Staging::new(&out, "test").unwrap();
        assert_eq!(names(&out), vec![MARKER, "a.csv", "b.csv"]);
        assert_eq!(fs::read_to_string(out.join("a.csv")).unwrap(), "1");
        drop(s);
        assert_eq!(names(tmp.path()), vec!["out"], "leftovers are removed");
    }

    #[test]
    fn a_locked_output_is_refused_naming_it() {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("out");
        let held = lock(&out).unwrap();
        let e = Staging::new(&out, "test").err().unwrap().to_string();
        assert!(
            e.contains(&format!(
                "{} is in use by another impadm run",
                out.display()
            )) && e.contains(&format!("process {}", std::process::id())),
            "{e}"
        );
        // The same folder by another path.
        let e = lock(&tmp.path().join(".").join("out"))
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("in use"), "{e}");
        drop(held);
        assert!(names(tmp.path()).is_empty(), "the lock file is removed");
        drop(Staging::new(&out, "test").unwrap());
    }

    #[test]
    fn atomic_writes_replace_and_leave_no_temporary() {
        let tmp = tempfile::tempdir().unwrap();
        let p = tmp.path().join("r.json");
        write_atomic(&p, "1").unwrap();
        write_atomic(&p, "2").unwrap();
        assert_eq!(fs::read_to_string(&p).unwrap(), "2");
        assert_eq!(names(tmp.path()), vec!["r.json"]);
        let e = write_atomic(&tmp.path().join("no/such/r.json"), "x")
            .unwrap_err()
            .to_string();
        assert!(e.contains("no/such/r.json"), "{e}");
    }
}
