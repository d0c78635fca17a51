//! Where the benches find the example-robot-data URDFs.

use std::path::PathBuf;

/// The example-robot-data `robots` folder: `$WBC_ROBOTS_DIR`, else the one in `../.venv`.
pub fn robots_dir() -> PathBuf {
    if let Ok(dir) = std::env::var("WBC_ROBOTS_DIR") {
        return PathBuf::from(dir);
    }
    let lib = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../.venv/lib");
    let found = std::fs::read_dir(&lib).ok().and_then(|entries| {
        entries
            .flatten()
            .map(|e| {
                e.path()
                    .join("site-packages/cmeel.prefix/share/example-robot-data/robots")
            })
            .find(|p| p.is_dir())
    });
    found.unwrap_or_else(|| {
        panic!(
            "example-robot-data not found under {}: run `make venv` or set WBC_ROBOTS_DIR to its robots folder",
            lib.display()
        )
    })
}
