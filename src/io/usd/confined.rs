//! The asset resolver a stage is opened with: OpenUSD's default resolution
//! (anchored paths, search paths, `.usdz` members), confined to the stage's
//! own folder.
//!
//! A stage from an untrusted source may reference, sublayer or pay-load any
//! path (`/etc/passwd`, `../../secret.usda`). Every path the composition
//! resolves is checked against the canonical folder of the root layer once
//! links and `..` are resolved (as [`crate::io::paths::inside`] checks
//! glTF's buffers); one outside is not opened and is recorded, and
//! [`super::open_stage`] refuses the stage naming it. A `.usdz` member is
//! judged by its package file. Folders given to `--allow-path`
//! ([`crate::io::paths::allow`]) are reachable too.

use openusd::ar::{self, Asset, AssetInfo, DefaultResolver, ResolvedPath, Resolver};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// The default resolver, refusing paths outside `root`.
pub struct Confined {
    inner: DefaultResolver,
    root: PathBuf,
    refused: Arc<Mutex<Vec<String>>>,
}

impl Confined {
    /// A resolver confined to the folder of the root layer `layer`, and the
    /// list where it records what it refused.
    pub fn new(layer: &Path) -> (Confined, Arc<Mutex<Vec<String>>>) {
        let folder = layer
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        let root = folder
            .canonicalize()
            .unwrap_or_else(|_| folder.to_path_buf());
        let refused = Arc::new(Mutex::new(Vec::new()));
        (
            Confined {
                inner: DefaultResolver::new(),
                root,
                refused: Arc::clone(&refused),
            },
            refused,
        )
    }

    /// Whether `resolved` (a file, or a `.usdz` member by its package) lies
    /// in the root folder.
    fn allows(&self, resolved: &ResolvedPath) -> bool {
        let text = resolved.to_string_lossy();
        let file = if ar::is_package_relative_path(&text) {
            match ar::split_package_relative_path_outer(&text) {
                Some((package, _)) => PathBuf::from(package),
                None => return false,
            }
        } else {
            resolved.to_path_buf()
        };
        match file.canonicalize() {
            Ok(f) => crate::io::paths::reachable(&self.root, &f),
            // Missing: nothing is read from it.
            Err(_) => true,
        }
    }

    fn refuse(&self, what: &str) {
        if let Ok(mut list) = self.refused.lock() {
            if !list.iter().any(|w| w == what) {
                list.push(what.to_string());
            }
        }
    }
}

impl Resolver for Confined {
    fn create_identifier(&self, asset_path: &str, anchor: Option<&ResolvedPath>) -> String {
        self.inner.create_identifier(asset_path, anchor)
    }

    fn resolve(&self, asset_path: &str) -> Option<ResolvedPath> {
        let resolved = self.inner.resolve(asset_path)?;
        if self.allows(&resolved) {
            Some(resolved)
        } else {
            self.refuse(asset_path);
            None
        }
    }

    fn resolve_for_new_asset(&self, asset_path: &str) -> Option<ResolvedPath> {
        self.inner
            .resolve_for_new_asset(asset_path)
            .filter(|r| self.allows(r))
    }

    fn open_asset(&self, resolved_path: &ResolvedPath) -> std::io::Result<Box<dyn Asset>> {
        if !self.allows(resolved_path) {
            self.refuse(&resolved_path.to_string_lossy());
            return Err(std::io::Error::new(
                std::io::ErrorKind::PermissionDenied,
                "outside the stage's folder",
            ));
        }
        self.inner.open_asset(resolved_path)
    }

    fn get_asset_info(&self, asset_path: &str, resolved_path: &ResolvedPath) -> AssetInfo {
        self.inner.get_asset_info(asset_path, resolved_path)
    }

    fn get_modification_timestamp(
        &self,
        asset_path: &str,
        resolved_path: &ResolvedPath,
    ) -> Option<std::time::SystemTime> {
        self.inner
            .get_modification_timestamp(asset_path, resolved_path)
    }

    fn identity(&self) -> String {
        self.inner.identity()
    }
}

/// Refuses the stage at `path` when the resolver has refused a path.
pub fn check(refused: &Mutex<Vec<String>>, path: &Path) -> Result<(), crate::io::ReadError> {
    let outside = refused.lock().map(|l| l.clone()).unwrap_or_default();
    match outside.first() {
        Some(first) => Err(crate::io::ReadError::malformed(
            path,
            crate::io::Location::File,
            format!(
                "refers to {first}, which lies outside the stage's folder; {}",
                crate::io::paths::ALLOW_HINT
            ),
        )),
        None => Ok(()),
    }
}
