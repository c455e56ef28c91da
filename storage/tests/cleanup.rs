//! Spill and temporary files never outlive a build: dropped without finish, unwound by a
//! panic, failed in finish, or removed through the registry a signal handler uses. (One
//! test binary of its own: the registry is process-wide.)

use std::path::{Path, PathBuf};

use radphoton_storage::{cleanup, BuildOptions, MapBuilder, MapKind, Photon};

fn opts() -> BuildOptions {
    BuildOptions {
        chunk_photons: 64,
        block_photons: 256,
        group_photons: 8,
        // Small enough that runs are spilled while photons are pushed.
        memory_budget: 20_000,
        ..Default::default()
    }
}

fn push_some(b: &MapBuilder, n: usize) {
    let mut s = b.sink();
    for i in 0..n {
        s.push(Photon {
            pos: [i as f64, (i % 7) as f64, 0.5],
            ..Default::default()
        });
    }
}

fn entries(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    v.sort();
    v
}

#[test]
fn no_spill_or_temporary_file_survives_a_build() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.gpm");

    // Dropped without finish: the spill directory (with runs in it) goes.
    let b = MapBuilder::new(&path, MapKind::Global, opts()).unwrap();
    let spill = b.spill_path().to_path_buf();
    push_some(&b, 3000);
    assert!(
        std::fs::read_dir(&spill).unwrap().count() > 1,
        "runs spilled"
    );
    assert_eq!(cleanup::temporary_paths(), vec![spill.clone()]);
    drop(b);
    assert!(entries(dir.path()).is_empty());
    assert!(cleanup::temporary_paths().is_empty());

    // A tracing thread panics: unwinding drops its sink and the builder.
    let seen = std::sync::Mutex::new(PathBuf::new());
    let r = std::panic::catch_unwind(|| {
        let b = MapBuilder::new(&path, MapKind::Global, opts()).unwrap();
        *seen.lock().unwrap() = b.spill_path().to_path_buf();
        std::thread::scope(|s| {
            let mut sink = b.sink();
            s.spawn(move || {
                for i in 0..3000 {
                    sink.push(Photon {
                        pos: [i as f64, 0.0, 0.0],
                        ..Default::default()
                    });
                }
                panic!("tracer failed");
            });
        });
    });
    assert!(r.is_err());
    assert!(!seen.lock().unwrap().exists());
    assert!(entries(dir.path()).is_empty(), "{:?}", entries(dir.path()));

    // finish fails at the rename (the destination is a non-empty directory): neither the
    // temporary map nor the spill directory is left, and the directory is untouched.
    let blocker = dir.path().join("taken.gpm");
    std::fs::create_dir(&blocker).unwrap();
    std::fs::write(blocker.join("keep"), b"x").unwrap();
    let b = MapBuilder::new(&blocker, MapKind::Global, opts()).unwrap();
    push_some(&b, 3000);
    assert!(b.finish().is_err());
    assert_eq!(entries(dir.path()), vec![blocker.clone()]);
    assert_eq!(entries(&blocker), vec![blocker.join("keep")]);
    assert!(cleanup::temporary_paths().is_empty());

    // What a signal handler does: remove everything registered, while a build lives.
    let b = MapBuilder::new(&path, MapKind::Global, opts()).unwrap();
    push_some(&b, 3000);
    let spill = b.spill_path().to_path_buf();
    assert!(spill.exists());
    assert_eq!(cleanup::remove_temporary_files(), 1);
    assert!(!spill.exists());
    // The interrupted build then fails rather than writing a map.
    assert!(b.finish().is_err());
    assert!(!path.exists());
    assert_eq!(entries(dir.path()), vec![blocker]);
}
