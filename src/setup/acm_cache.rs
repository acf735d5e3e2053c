//! The allowed-collision matrix cache: a sampled matrix kept in the user's cache folder, keyed by
//! the robot geometry and the sampling options ([`geometry_key`]), so the sampling runs once per
//! robot set-up rather than once per process.

use std::path::PathBuf;

use crate::collision::{AcmOptions, AllowedCollisions, CollisionWorld, NamedMatrix, geometry_key};

/// The matrix for `world`: read from the cache when an earlier run sampled the same geometry with
/// the same options, sampled (and written to the cache) otherwise. With `opts.cache` off, or no
/// cache folder, it is sampled.
pub fn cached_or_sampled(world: &CollisionWorld, opts: &AcmOptions) -> AllowedCollisions {
    let file = opts
        .cache
        .then(|| cache_dir().map(|d| d.join(format!("acm-{:016x}.ron", geometry_key(world, opts)))))
        .flatten();
    let cached = file.as_deref().and_then(|f| {
        let named: NamedMatrix = ron::from_str(&std::fs::read_to_string(f).ok()?).ok()?;
        AllowedCollisions::from_named(&named, world)
    });
    if let Some(acm) = cached {
        return acm;
    }
    let acm = AllowedCollisions::sample(world, opts);
    if let Some(f) = file
        && let Ok(text) = ron::to_string(&acm.named(world))
    {
        // a cache that cannot be written costs only time on the next run
        let _ = crate::output::write_atomic(&f, text.as_bytes());
    }
    acm
}

/// `SHAREDGRASP_CACHE`, else `$XDG_CACHE_HOME/sharedgrasp`, else `~/.cache/sharedgrasp`.
fn cache_dir() -> Option<PathBuf> {
    let env = |k: &str| {
        std::env::var_os(k)
            .filter(|v| !v.is_empty())
            .map(PathBuf::from)
    };
    env("SHAREDGRASP_CACHE")
        .or_else(|| env("XDG_CACHE_HOME").map(|d| d.join("sharedgrasp")))
        .or_else(|| env("HOME").map(|d| d.join(".cache/sharedgrasp")))
}
