//! Where an output really goes and what it must not replace, and where an
//! asset's references may point.
//!
//! An output written through a temporary file and a rename would replace
//! whatever stood at its path. So a symbolic link is followed to its target,
//! which is written (atomically, beside the target) while the link stays; a
//! path that holds something other than a regular file (a device, a pipe, a
//! socket, a folder) is refused; and [`same_file`] lets a job refuse an
//! output that is one of its inputs, by device and inode rather than by
//! name.

use std::io::{Error, ErrorKind};
use std::path::{Path, PathBuf};
use std::sync::RwLock;

/// The most links followed, as Linux's `ELOOP` limit.
const MAX_LINKS: usize = 40;

/// The file an output at `path` replaces: `path` with its symbolic links
/// followed. Refuses a path that holds anything but a regular file, and a
/// loop of links.
pub fn target(path: &Path) -> std::io::Result<PathBuf> {
    let mut p = path.to_path_buf();
    for _ in 0..MAX_LINKS {
        let meta = match std::fs::symlink_metadata(&p) {
            Ok(m) => m,
            Err(e) if e.kind() == ErrorKind::NotFound => return Ok(p),
            Err(e) => return Err(e),
        };
        let kind = meta.file_type();
        if kind.is_symlink() {
            let to = std::fs::read_link(&p)?;
            p = match p.parent() {
                Some(dir) if to.is_relative() => dir.join(to),
                _ => to,
            };
            continue;
        }
        if kind.is_file() {
            return Ok(p);
        }
        let what = if kind.is_dir() {
            "a folder"
        } else {
            "a device, pipe or socket"
        };
        return Err(Error::new(
            ErrorKind::InvalidInput,
            format!(
                "{} is {what}, not a file: refusing to replace it",
                p.display()
            ),
        ));
    }
    Err(Error::new(
        ErrorKind::InvalidInput,
        format!(
            "more than {MAX_LINKS} symbolic links from {}",
            path.display()
        ),
    ))
}

/// Why an output path is refused before any work.
#[derive(Debug, thiserror::Error)]
pub enum OutputRefused {
    /// The output is one of the job's inputs.
    #[error("{}: is the input {}; refusing to overwrite it (choose another output)", output.display(), input.display())]
    Same { output: PathBuf, input: PathBuf },
    /// `-`, which would be a file named "-", not standard output.
    #[error("-o -: stoneweather writes files, not standard output; name the file")]
    Stdout,
    /// The folder the output would go in does not exist.
    #[error("{}: the folder {} does not exist", output.display(), parent.display())]
    NoFolder { output: PathBuf, parent: PathBuf },
    /// A folder output (`weather -o DIR`) that names something else.
    #[error("-o {}: is not a folder; weather writes a folder of files (choose a folder, new or existing)", .0.display())]
    NotFolder(PathBuf),
    /// What stands at the path is not a file it may replace.
    #[error("{}: {message}", output.display())]
    Target { output: PathBuf, message: String },
}

/// Refuses, before any work, an `output` that is the file `input` (by
/// [`same_file`]), that is `-`, whose folder is missing, or that holds
/// something other than a regular file (see [`target`]).
pub fn check_output(input: &Path, output: &Path) -> Result<(), OutputRefused> {
    if output.as_os_str() == "-" {
        return Err(OutputRefused::Stdout);
    }
    if same_file(input, output) {
        return Err(OutputRefused::Same {
            output: output.to_path_buf(),
            input: input.to_path_buf(),
        });
    }
    let target = target(output).map_err(|e| OutputRefused::Target {
        output: output.to_path_buf(),
        message: e.to_string(),
    })?;
    if let Some(parent) = target.parent().filter(|p| !p.as_os_str().is_empty()) {
        if !parent.is_dir() {
            return Err(OutputRefused::NoFolder {
                output: output.to_path_buf(),
                parent: parent.to_path_buf(),
            });
        }
    }
    Ok(())
}

/// [`check_output`] for the file `name` of an output folder `dir`, which
/// the job creates where it is missing: refuses a `dir` that is not a
/// folder, and within an existing one what `check_output` refuses.
pub fn check_output_in(input: &Path, dir: &Path, name: &str) -> Result<(), OutputRefused> {
    if dir.as_os_str() == "-" {
        return Err(OutputRefused::Stdout);
    }
    match std::fs::metadata(dir) {
        Ok(m) if m.is_dir() => check_output(input, &dir.join(name)),
        Ok(_) => Err(OutputRefused::NotFolder(dir.to_path_buf())),
        Err(_) => Ok(()),
    }
}

/// The folders besides an asset's own that its references may reach
/// (`--allow-path`), canonical. Process-wide, like the interrupt flag: the
/// command line sets it once, before any file is read.
static ALLOWED: RwLock<Vec<PathBuf>> = RwLock::new(Vec::new());

/// Why a folder cannot be allowed.
#[derive(Debug, thiserror::Error)]
#[error("--allow-path {}: {problem}", path.display())]
pub struct AllowPathError {
    pub path: PathBuf,
    pub problem: String,
}

/// Lets asset references reach into `folders` as well as their asset's own
/// folder (each must be an existing folder; its links are resolved now).
/// Replaces any earlier list.
pub fn allow(folders: &[PathBuf]) -> Result<(), AllowPathError> {
    let mut canonical = Vec::with_capacity(folders.len());
    for f in folders {
        let refuse = |problem: String| AllowPathError {
            path: f.clone(),
            problem,
        };
        let c = f.canonicalize().map_err(|e| refuse(e.to_string()))?;
        if !c.is_dir() {
            return Err(refuse("not a folder".into()));
        }
        canonical.push(c);
    }
    if let Ok(mut list) = ALLOWED.write() {
        *list = canonical;
    }
    Ok(())
}

/// Whether the canonical file `file` lies in the canonical folder `root` or
/// in a folder [`allow`]ed.
pub(crate) fn reachable(root: &Path, file: &Path) -> bool {
    file.starts_with(root)
        || ALLOWED
            .read()
            .is_ok_and(|list| list.iter().any(|a| file.starts_with(a)))
}

/// What a refusal of a reference adds: how to allow more.
pub(crate) const ALLOW_HINT: &str =
    "an asset's files must lie in its folder (--allow-path DIR allows another)";

/// The file `relative` names from `folder`, where it lies inside the folder
/// (or a folder [`allow`]ed) once links and `..` are resolved: an asset's
/// references may not reach the rest of the machine (`/etc/passwd`,
/// `../../secret`). The message says why not.
pub fn inside(folder: &Path, relative: &Path) -> Result<PathBuf, String> {
    let base = if folder.as_os_str().is_empty() {
        Path::new(".")
    } else {
        folder
    };
    let joined = base.join(relative);
    let Ok(root) = base.canonicalize() else {
        return Ok(joined);
    };
    let Ok(file) = joined.canonicalize() else {
        if relative.is_absolute() {
            return Err(format!(
                "{} is an absolute path outside the asset's folder; {ALLOW_HINT}",
                relative.display()
            ));
        }
        // Missing: the read that follows says so, naming the file.
        return Ok(joined);
    };
    if reachable(&root, &file) {
        Ok(file)
    } else {
        Err(format!(
            "{} lies outside the asset's folder {}; {ALLOW_HINT}",
            relative.display(),
            root.display()
        ))
    }
}

/// Whether `a` and `b` are the same existing file (same device and inode,
/// whatever the names and links).
pub fn same_file(a: &Path, b: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (std::fs::metadata(a), std::fs::metadata(b)) {
        (Ok(x), Ok(y)) => x.dev() == y.dev() && x.ino() == y.ino(),
        _ => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::write_atomic;

    #[test]
    fn a_link_is_written_through_and_stays_a_link() {
        let dir = tempfile::tempdir().unwrap();
        let real = dir.path().join("real.bin");
        std::fs::write(&real, b"old").unwrap();
        let link = dir.path().join("link.bin");
        std::os::unix::fs::symlink("real.bin", &link).unwrap();
        write_atomic(&link, b"new").unwrap();
        assert!(std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink());
        assert_eq!(std::fs::read(&real).unwrap(), b"new");
        // A dangling link makes its target.
        let dangling = dir.path().join("dangling.bin");
        std::os::unix::fs::symlink("made.bin", &dangling).unwrap();
        write_atomic(&dangling, b"made").unwrap();
        assert_eq!(std::fs::read(dir.path().join("made.bin")).unwrap(), b"made");
        // No temporary file is left beside either.
        let names: Vec<String> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert!(names.iter().all(|n| !n.contains("partial")), "{names:?}");
    }

    #[test]
    fn a_folder_a_pipe_and_a_link_loop_are_refused_untouched() {
        let dir = tempfile::tempdir().unwrap();
        let folder = dir.path().join("folder");
        std::fs::create_dir(&folder).unwrap();
        let err = write_atomic(&folder, b"x").unwrap_err();
        assert!(err.to_string().contains("a folder"), "{err}");
        assert!(folder.is_dir());
        let fifo = dir.path().join("fifo");
        let made = std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap();
        assert!(made.success());
        let err = write_atomic(&fifo, b"x").unwrap_err();
        assert!(err.to_string().contains("device, pipe or socket"), "{err}");
        use std::os::unix::fs::FileTypeExt;
        assert!(std::fs::symlink_metadata(&fifo)
            .unwrap()
            .file_type()
            .is_fifo());
        let (a, b) = (dir.path().join("a"), dir.path().join("b"));
        std::os::unix::fs::symlink("b", &a).unwrap();
        std::os::unix::fs::symlink("a", &b).unwrap();
        let err = write_atomic(&a, b"x").unwrap_err();
        assert!(err.to_string().contains("symbolic links"), "{err}");
    }

    #[test]
    fn references_stay_in_the_asset_folder() {
        let dir = tempfile::tempdir().unwrap();
        let asset = dir.path().join("asset");
        std::fs::create_dir_all(asset.join("sub")).unwrap();
        std::fs::write(asset.join("sub/data.bin"), b"1").unwrap();
        std::fs::write(dir.path().join("secret.bin"), b"2").unwrap();
        std::os::unix::fs::symlink("../secret.bin", asset.join("link.bin")).unwrap();
        let ok = inside(&asset, Path::new("sub/../sub/data.bin")).unwrap();
        assert_eq!(std::fs::read(ok).unwrap(), b"1");
        for bad in [
            "../secret.bin",
            "sub/../../secret.bin",
            "link.bin",
            "/etc/hostname",
        ] {
            let err = inside(&asset, Path::new(bad)).unwrap_err();
            assert!(err.contains(bad), "{bad}: {err}");
        }
    }

    #[test]
    fn the_same_file_under_two_names_is_the_same_file() {
        let dir = tempfile::tempdir().unwrap();
        let real = dir.path().join("mesh.obj");
        std::fs::write(&real, b"v 0 0 0\n").unwrap();
        let link = dir.path().join("alias.obj");
        std::os::unix::fs::symlink(&real, &link).unwrap();
        let hard = dir.path().join("hard.obj");
        std::fs::hard_link(&real, &hard).unwrap();
        let other = dir.path().join("other.obj");
        std::fs::write(&other, b"v 0 0 0\n").unwrap();
        assert!(same_file(&real, &link) && same_file(&real, &hard));
        assert!(same_file(&real, &dir.path().join("./mesh.obj")));
        assert!(!same_file(&real, &other));
        assert!(!same_file(&real, &dir.path().join("missing.obj")));
    }
}
