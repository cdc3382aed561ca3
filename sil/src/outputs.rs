//! Outputs never overwrite inputs.
//!
//! Every command that writes files (`run --out/--summary`, `replay --out`, `export --csv`,
//! `plot --out`, `mc-merge --out`) first records its inputs in an [`Inputs`], then checks
//! each file it is about to write (or remove) with [`Inputs::check`] or [`Inputs::claim`].
//! Two paths are the same file when
//!
//! - they resolve to the same place ([`resolve`]: absolute, `.` and `..` applied, symbolic
//!   links followed, also a dangling final one, for paths that do not exist yet), or
//! - they name the same file on disk, by (device, inode) ([`FileId`]): a hard link, or a
//!   symbolic link that [`resolve`] could not see through.
//!
//! The checks only read the file system; an input is never modified. [`check_outputs`]
//! adds what `run` and `replay` need of a named output file: not a directory, its
//! directory created, and writable (probed without truncating it) before any work.

use std::collections::HashMap;
use std::fmt;
use std::io;
use std::path::{Component, Path, PathBuf};

/// Identity of a file on its file system: (device, inode). Two paths with the same
/// identity are one file, whatever their names (hard links, symbolic links).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct FileId {
    /// `st_dev`.
    pub dev: u64,
    /// `st_ino`.
    pub ino: u64,
}

impl FileId {
    /// The identity of the file `path` names, following symbolic links; `None` when
    /// there is no such file (or it cannot be examined).
    #[must_use]
    pub fn of(path: &Path) -> Option<FileId> {
        use std::os::unix::fs::MetadataExt as _;
        std::fs::metadata(path).ok().map(|m| FileId {
            dev: m.dev(),
            ino: m.ino(),
        })
    }
}

/// Where writing `path` would land: an absolute path with `.` and `..` applied and every
/// symbolic link followed. For a path that does not exist yet, the longest existing
/// ancestor is made canonical and the rest appended (its `..` pop the components that
/// will be created as directories); a dangling symbolic link at the end is followed to
/// where it points, as opening it for writing would.
#[must_use]
pub fn resolve(path: &Path) -> PathBuf {
    resolve_at_depth(path, 0)
}

/// Symbolic links followed at most (as the kernel's `ELOOP` limit).
const MAX_LINKS: usize = 40;

fn resolve_at_depth(path: &Path, depth: usize) -> PathBuf {
    let abs = if path.is_absolute() {
        path.to_path_buf()
    } else {
        match std::env::current_dir() {
            Ok(d) => d.join(path),
            Err(_) => path.to_path_buf(),
        }
    };
    if let Ok(p) = abs.canonicalize() {
        return p;
    }
    // A dangling symbolic link: writing it creates its target.
    if depth < MAX_LINKS {
        if let (Ok(target), Some(dir)) = (std::fs::read_link(&abs), abs.parent()) {
            return resolve_at_depth(&dir.join(target), depth + 1);
        }
    }
    let components: Vec<Component<'_>> = abs.components().collect();
    for split in (1..components.len()).rev() {
        let prefix: PathBuf = components[..split].iter().collect();
        if let Ok(mut base) = prefix.canonicalize() {
            for c in &components[split..] {
                match c {
                    Component::ParentDir => {
                        base.pop();
                    }
                    Component::Normal(name) => base.push(name),
                    Component::CurDir | Component::RootDir | Component::Prefix(_) => {}
                }
            }
            return base;
        }
    }
    abs
}

/// Whether a recorded path is read or written by the command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Role {
    Input,
    Output,
}

/// One recorded file or directory.
#[derive(Debug, Clone)]
struct Entry {
    /// How the command names it (`--scenario`, `the log`).
    what: String,
    /// As given.
    path: PathBuf,
    /// [`resolve`]d when recorded.
    resolved: PathBuf,
    /// Its identity when recorded (`None`: it did not exist).
    id: Option<FileId>,
    /// Read or written.
    role: Role,
}

impl Entry {
    fn new(what: &str, path: &Path, role: Role) -> Self {
        Self {
            what: what.to_owned(),
            path: path.to_path_buf(),
            resolved: resolve(path),
            id: FileId::of(path),
            role,
        }
    }
}

/// The files and directories a command reads, recorded before it writes anything, and
/// the outputs it has claimed so far (so that two outputs cannot be one file either).
/// Looked up by resolved path and by identity, so that checking is fast for the
/// thousands of run files of a campaign.
#[derive(Debug, Clone, Default)]
pub struct Inputs {
    entries: Vec<Entry>,
    by_path: HashMap<PathBuf, usize>,
    by_id: HashMap<FileId, usize>,
}

impl Inputs {
    /// No inputs yet.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Record the input `path`, which the command calls `what` (e.g. `--scenario`).
    pub fn add(&mut self, what: &str, path: &Path) -> &mut Self {
        self.push(Entry::new(what, path, Role::Input));
        self
    }

    fn push(&mut self, e: Entry) {
        let i = self.entries.len();
        self.by_path.entry(e.resolved.clone()).or_insert(i);
        if let Some(id) = e.id {
            self.by_id.entry(id).or_insert(i);
        }
        self.entries.push(e);
    }

    /// Record the directory `dir` and every entry in it (not recursively) as inputs
    /// called `what` (an unreadable or missing directory records only itself).
    pub fn add_dir(&mut self, what: &str, dir: &Path) -> &mut Self {
        self.add(what, dir);
        if let Ok(entries) = std::fs::read_dir(dir) {
            let mut paths: Vec<PathBuf> = entries.flatten().map(|e| e.path()).collect();
            paths.sort();
            for p in paths {
                self.add(what, &p);
            }
        }
        self
    }

    /// Check that writing (or removing) `path`, which the command calls `what` (e.g.
    /// `--out`), touches none of the recorded inputs and claimed outputs.
    pub fn check(&self, what: &str, path: &Path) -> Result<(), OutputError> {
        let resolved = resolve(path);
        let by_path = self.by_path.get(&resolved).map(|&i| (i, true));
        let by_id = || FileId::of(path).and_then(|id| self.by_id.get(&id)).map(|&i| (i, false));
        match by_path.or_else(by_id) {
            None => Ok(()),
            Some((i, same_place)) => {
                let e = &self.entries[i];
                Err(OutputError::SameFile {
                    what: what.to_owned(),
                    path: path.to_path_buf(),
                    other_what: e.what.clone(),
                    other_path: e.path.clone(),
                    other_is_output: e.role == Role::Output,
                    how: How::of(path, &e.path, same_place),
                })
            }
        }
    }

    /// [`check`](Self::check) `path`, then record it as an output, so that no later
    /// output may be the same file.
    pub fn claim(&mut self, what: &str, path: &Path) -> Result<(), OutputError> {
        self.check(what, path)?;
        self.push(Entry::new(what, path, Role::Output));
        Ok(())
    }
}

/// How an output turned out to be the same file as another path.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum How {
    /// The very same path.
    SamePath,
    /// Another spelling of the same path (`..`, `.`, a symbolic link on the way).
    OtherPath,
    /// The output is a symbolic link to it.
    Symlink,
    /// The output is a hard link of it (same device and inode, another name).
    HardLink,
}

impl How {
    fn of(output: &Path, other: &Path, same_place: bool) -> How {
        let is_link = std::fs::symlink_metadata(output).is_ok_and(|m| m.file_type().is_symlink());
        if is_link {
            How::Symlink
        } else if same_place && output == other {
            How::SamePath
        } else if same_place {
            How::OtherPath
        } else {
            How::HardLink
        }
    }

    fn describe(self) -> &'static str {
        match self {
            How::SamePath => "",
            How::OtherPath => " (the same path, spelt another way)",
            How::Symlink => " (a symbolic link to it)",
            How::HardLink => " (a hard link to it: same device and inode)",
        }
    }
}

/// Why an output may not be written.
#[derive(Debug)]
#[non_exhaustive]
pub enum OutputError {
    /// The output is one of the command's inputs, or another of its outputs.
    SameFile {
        /// How the command calls the output (`--out`, `the CSV of /plant/truth`).
        what: String,
        /// The output as given.
        path: PathBuf,
        /// How the command calls the other file.
        other_what: String,
        /// The other file as given.
        other_path: PathBuf,
        /// The other file is an output too.
        other_is_output: bool,
        /// How they are the same.
        how: How,
    },
    /// The output names a directory where a file is expected.
    Directory {
        /// The option (`--out`).
        what: String,
        /// The directory.
        path: PathBuf,
    },
    /// The output's directory could not be created.
    CreateDir {
        /// The option.
        what: String,
        /// The directory.
        dir: PathBuf,
        /// The I/O error.
        source: io::Error,
    },
    /// The output cannot be opened for writing.
    NotWritable {
        /// The option.
        what: String,
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: io::Error,
    },
}

impl OutputError {
    /// The error without the output's name and path at its start (for errors that name
    /// the file themselves): `is the same file as …\n  = help: …`.
    #[must_use]
    pub fn reason(&self) -> String {
        match self {
            OutputError::SameFile {
                what,
                other_what,
                other_path,
                other_is_output,
                how,
                ..
            } => {
                let other = format!("{other_what} {}", other_path.display());
                let kind = if other_path.is_dir() { "directory" } else { "file" };
                let harm = match (*other_is_output, kind) {
                    (true, _) => "one output would overwrite the other",
                    (false, "directory") => "writing into it would overwrite or remove that input's files",
                    (false, _) => "writing it would destroy that input",
                };
                format!(
                    "is the same {kind} as {other}{}: {harm}\n  = help: give {what} a path that is none of the command's inputs or other outputs (a new file name, or another directory)",
                    how.describe()
                )
            }
            OutputError::Directory { path, .. } => format!(
                "that is a directory\n  = help: give a file name, e.g. {}",
                path.join("flight.mcap").display()
            ),
            OutputError::CreateDir { dir, source, .. } if dir.exists() && !dir.is_dir() => format!(
                "cannot create its directory {}: that is a file ({source})\n  = help: choose a path in a directory you may write to",
                dir.display()
            ),
            OutputError::CreateDir { dir, source, .. } => format!(
                "cannot create its directory {}: {source}\n  = help: choose a path in a directory you may write to",
                dir.display()
            ),
            OutputError::NotWritable { source, .. } => format!(
                "cannot be written: {source}\n  = help: choose a path you may write to (checked before the flight, so nothing was flown)"
            ),
        }
    }
}

impl fmt::Display for OutputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (what, path) = match self {
            OutputError::SameFile { what, path, .. }
            | OutputError::Directory { what, path }
            | OutputError::NotWritable { what, path, .. } => (what, path),
            OutputError::CreateDir { what, dir, .. } => (what, dir),
        };
        if let OutputError::CreateDir { .. } = self {
            write!(f, "{what}: {}", self.reason())
        } else {
            write!(f, "{what} {}: {}", path.display(), self.reason())
        }
    }
}

impl std::error::Error for OutputError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            OutputError::CreateDir { source, .. } | OutputError::NotWritable { source, .. } => Some(source),
            _ => None,
        }
    }
}

impl From<OutputError> for String {
    fn from(e: OutputError) -> Self {
        e.to_string()
    }
}

/// Check, before any work, the files a command will write: none is a directory, none is
/// one of the command's inputs or another of its outputs (by path, `..` and symbolic
/// links resolved, and by device and inode), each one's directory exists (it is created
/// if missing) and each one can be opened for writing. `outputs` and `inputs` pair a
/// flag (`--out`) with its path.
///
/// The writability probe opens the file for writing without truncating it, and removes
/// it again if it did not exist: an existing file keeps its bytes until the command
/// writes it.
pub fn check_outputs(outputs: &[(&str, &Path)], inputs: &[(&str, &Path)]) -> Result<(), OutputError> {
    let mut guard = Inputs::new();
    for (what, path) in inputs {
        guard.add(what, path);
    }
    for (what, path) in outputs {
        if path.is_dir() {
            return Err(OutputError::Directory {
                what: (*what).to_owned(),
                path: path.to_path_buf(),
            });
        }
        guard.claim(what, path)?;
    }
    for (what, path) in outputs {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|source| OutputError::CreateDir {
                what: (*what).to_owned(),
                dir: dir.to_path_buf(),
                source,
            })?;
        }
        probe_writable(what, path)?;
    }
    Ok(())
}

/// Open `path` for writing without truncating it; remove it again if this created it.
fn probe_writable(what: &str, path: &Path) -> Result<(), OutputError> {
    let existed = path.exists();
    // Where a dangling symbolic link would create its target.
    let target = resolve(path);
    std::fs::OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(false)
        .open(path)
        .map_err(|source| OutputError::NotWritable {
            what: what.to_owned(),
            path: path.to_path_buf(),
            source,
        })?;
    if !existed {
        let created = if target.exists() { target } else { path.to_path_buf() };
        std::fs::remove_file(&created).map_err(|source| OutputError::NotWritable {
            what: what.to_owned(),
            path: path.to_path_buf(),
            source,
        })?;
    }
    Ok(())
}

#[cfg(test)]
mod unit {
    use super::*;
    use std::os::unix::fs::symlink;

    fn setup() -> (tempfile::TempDir, PathBuf) {
        let tmp = tempfile::tempdir().unwrap();
        let input = tmp.path().join("in.toml");
        std::fs::write(&input, "input bytes").unwrap();
        (tmp, input)
    }

    fn refused(inputs: &Inputs, path: &Path) -> How {
        match inputs.check("--out", path) {
            Err(OutputError::SameFile { how, .. }) => how,
            other => panic!("{} accepted: {other:?}", path.display()),
        }
    }

    #[test]
    fn resolve_applies_dot_dot_and_links_of_missing_paths() {
        let (tmp, input) = setup();
        let d = tmp.path().canonicalize().unwrap();
        assert_eq!(resolve(&input), d.join("in.toml"));
        assert_eq!(resolve(&tmp.path().join("new/sub/../../in.toml")), d.join("in.toml"));
        assert_eq!(resolve(&tmp.path().join("./a/./b")), d.join("a/b"));
        let dangling = tmp.path().join("dangling");
        symlink("nowhere/x.mcap", &dangling).unwrap();
        assert_eq!(resolve(&dangling), d.join("nowhere/x.mcap"));
        let to_dir = tmp.path().join("to_dir");
        std::fs::create_dir(tmp.path().join("real")).unwrap();
        symlink(tmp.path().join("real"), &to_dir).unwrap();
        assert_eq!(resolve(&to_dir.join("new.mcap")), d.join("real/new.mcap"));
    }

    #[test]
    fn an_input_is_refused_by_path_link_and_inode() {
        let (tmp, input) = setup();
        let mut inputs = Inputs::new();
        inputs.add("--scenario", &input);
        assert_eq!(refused(&inputs, &input), How::SamePath);
        assert_eq!(refused(&inputs, &tmp.path().join("x/../in.toml")), How::OtherPath);
        let hard = tmp.path().join("hard.mcap");
        std::fs::hard_link(&input, &hard).unwrap();
        assert_eq!(refused(&inputs, &hard), How::HardLink);
        let soft = tmp.path().join("soft.mcap");
        symlink(&input, &soft).unwrap();
        assert_eq!(refused(&inputs, &soft), How::Symlink);
        // Another file is fine, existing or not.
        inputs.check("--out", &tmp.path().join("new.mcap")).unwrap();
        std::fs::write(tmp.path().join("other"), "x").unwrap();
        inputs.check("--out", &tmp.path().join("other")).unwrap();
        assert_eq!(std::fs::read_to_string(&input).unwrap(), "input bytes");
    }

    #[test]
    fn claimed_outputs_exclude_each_other_and_the_message_says_how_to_fix() {
        let (tmp, input) = setup();
        let mut inputs = Inputs::new();
        inputs.add("--scenario", &input);
        let out = tmp.path().join("a.json");
        inputs.claim("--out", &out).unwrap();
        let e = inputs.claim("--summary", &tmp.path().join("./a.json")).unwrap_err();
        let msg = e.to_string();
        assert!(msg.starts_with("--summary "), "{msg}");
        assert!(msg.contains("is the same file as --out"), "{msg}");
        assert!(msg.contains("one output would overwrite the other"), "{msg}");
        assert!(msg.contains("\n  = help: give --summary"), "{msg}");
        let hard = tmp.path().join("hard");
        std::fs::hard_link(&input, &hard).unwrap();
        let msg = inputs.check("--out", &hard).unwrap_err().to_string();
        assert!(msg.contains("--scenario"), "{msg}");
        assert!(msg.contains("hard link"), "{msg}");
        assert!(msg.contains("destroy"), "{msg}");
    }

    #[test]
    fn check_outputs_probes_without_truncating_and_leaves_no_file() {
        let (tmp, input) = setup();
        let existing = tmp.path().join("existing.json");
        std::fs::write(&existing, "keep me").unwrap();
        let new = tmp.path().join("sub/new.mcap");
        check_outputs(
            &[("--out", new.as_path()), ("--summary", existing.as_path())],
            &[("--scenario", input.as_path())],
        )
        .unwrap();
        assert!(!new.exists(), "the probe leaves no file");
        assert!(tmp.path().join("sub").is_dir(), "the directory is created");
        assert_eq!(std::fs::read_to_string(&existing).unwrap(), "keep me");
        // A parent that is a file, and a directory as the output.
        let under_file = input.join("x.json");
        let e = check_outputs(&[("--summary", under_file.as_path())], &[]).unwrap_err();
        assert!(matches!(e, OutputError::CreateDir { .. }), "{e}");
        let e = check_outputs(&[("--out", tmp.path())], &[]).unwrap_err();
        assert!(matches!(e, OutputError::Directory { .. }), "{e}");
        // A dangling symbolic link: probed, and its created target removed again.
        let dangling = tmp.path().join("dangling.mcap");
        symlink(tmp.path().join("target.mcap"), &dangling).unwrap();
        check_outputs(&[("--out", dangling.as_path())], &[]).unwrap();
        assert!(!tmp.path().join("target.mcap").exists());
        // The same path twice.
        let e = check_outputs(&[("--out", new.as_path()), ("--summary", new.as_path())], &[]).unwrap_err();
        assert!(
            matches!(
                e,
                OutputError::SameFile {
                    other_is_output: true,
                    ..
                }
            ),
            "{e}"
        );
        assert_eq!(std::fs::read_to_string(&input).unwrap(), "input bytes");
    }

    #[test]
    fn a_directory_and_its_files_are_inputs() {
        let (tmp, input) = setup();
        let mut inputs = Inputs::new();
        inputs.add_dir("the shard", tmp.path());
        assert_eq!(refused(&inputs, &input), How::SamePath);
        assert_eq!(refused(&inputs, tmp.path()), How::SamePath);
        let link = tmp.path().join("link");
        symlink(tmp.path(), &link).unwrap();
        assert_eq!(refused(&inputs, &link.join("in.toml")), How::OtherPath);
        inputs.check("--out", &tmp.path().join("new")).unwrap();
    }
}
