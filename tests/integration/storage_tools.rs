//! pmapinfo and pmaptool on maps built through the storage crate.

use std::path::Path;
use std::process::Output;

use crate::common::output_text;
use radphoton_storage::{
    BuildOptions, CacheOptions, Compression, MapBuilder, MapKind, Neighbours, Photon, PhotonMap,
};

const PMAPINFO: &str = env!("CARGO_BIN_EXE_pmapinfo");
const PMAPTOOL: &str = env!("CARGO_BIN_EXE_pmaptool");

fn run(exe: &str, args: &[&str], dir: &Path) -> Output {
    crate::common::run_tool(exe, args, dir)
}

/// A grid of `n` photons of flux `flux`, offset by `shift` so two maps differ.
fn make_map(path: &Path, n: usize, flux: f32, shift: f64, compression: Compression) {
    let opts = BuildOptions {
        command_line: format!("mkpmap -apg {} {n}", path.display()),
        block_photons: 256,
        compression,
        ..Default::default()
    };
    let b = MapBuilder::new(path, MapKind::Caustic, opts).unwrap();
    let mut sink = b.sink();
    for i in 0..n {
        let pos = [
            (i % 17) as f64 * 0.1 + shift,
            ((i / 17) % 13) as f64 * 0.1,
            (i / 221) as f64 * 0.1,
        ];
        sink.push(Photon {
            pos,
            dir: [0.0, 0.0, 1.0],
            flux: [flux; 3],
            source: 1,
            flags: 1,
        });
    }
    drop(sink);
    b.finish().unwrap();
}

#[test]
fn pmapinfo_reports_and_verifies() {
    let dir = tempfile::tempdir().unwrap();
    let map = dir.path().join("c.cpm");
    make_map(
        &map,
        2000,
        0.5,
        0.0,
        Compression::Zstd {
            level: 3,
            shuffle: true,
        },
    );
    // A finished map is as readable as any file the user creates (not a temp file's 0600).
    {
        use std::os::unix::fs::PermissionsExt;
        let plain = dir.path().join("plain");
        std::fs::File::create(&plain).unwrap();
        let mode = |p: &std::path::Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode(&map), mode(&plain));
    }
    let o = run(PMAPINFO, &["c.cpm"], dir.path());
    let t = output_text(&o);
    assert!(o.status.success(), "{t}");
    for want in [
        "c.cpm:",
        "Type:              Radphoton_Caustic_Photon_Map",
        &format!("Command line:      mkpmap -apg {} 2000", map.display()),
        "Photons:           2000",
        "Average flux:      5e-1",
        "Compression:       zstd:3+shuffle",
        // 2000 photons in blocks of at most 256, cut where Morton ranges cross cells.
        "Blocks:            11 of up to 256 photons",
        "Bytes per photon:  ",
        "Bounding box:      0.000000 0.000000 0.000000 .. 1.600000 1.200000 0.900000",
    ] {
        assert!(t.contains(want), "missing {want:?} in\n{t}");
    }
    let o = run(PMAPINFO, &["--verify", "c.cpm"], dir.path());
    assert!(
        o.status.success()
            && output_text(&o).contains("Verified:          11 blocks, 2000 photons"),
        "{}",
        output_text(&o)
    );

    // A flipped byte in the last block: plain pmapinfo still reads the header, --verify fails.
    let mut bytes = std::fs::read(&map).unwrap();
    let at = bytes.len() - 64 - 3;
    bytes[at] ^= 0x40;
    std::fs::write(&map, &bytes).unwrap();
    assert!(run(PMAPINFO, &["c.cpm"], dir.path()).status.success());
    let o = run(PMAPINFO, &["--verify", "c.cpm"], dir.path());
    assert!(!o.status.success());
    let t = output_text(&o);
    assert!(
        t.contains("c.cpm: checksum mismatch in block 10; the file is corrupt"),
        "{t}"
    );
    assert!(t.contains("pmapinfo: 1 of 1 map(s) failed"), "{t}");

    // A missing file names itself.
    let o = run(PMAPINFO, &["nothere.gpm"], dir.path());
    assert!(!o.status.success());
    assert!(
        output_text(&o).contains("nothere.gpm: cannot open photon map"),
        "{}",
        output_text(&o)
    );
}

#[test]
fn pmaptool_reencodes_and_merges() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("a.cpm");
    make_map(&a, 3000, 0.25, 0.0, Compression::Raw);
    let o = run(
        PMAPTOOL,
        &["reencode", "--zstd", "9", "a.cpm", "a9.cpm"],
        dir.path(),
    );
    assert!(o.status.success(), "{}", output_text(&o));
    let raw = PhotonMap::open(&a, CacheOptions::default()).unwrap();
    let z = PhotonMap::open(dir.path().join("a9.cpm"), CacheOptions::default()).unwrap();
    assert_eq!(
        z.header().compression,
        Compression::Zstd {
            level: 9,
            shuffle: true
        }
    );
    assert_eq!(z.header().command_line, raw.header().command_line);
    assert!(z.header().file_len < raw.header().file_len);
    let (mut x, mut y) = (Neighbours::new(), Neighbours::new());
    for at in [[0.0, 0.0, 0.0], [0.8, 0.6, 0.5], [1.6, 1.2, 1.0]] {
        raw.within_radius(at, 0.0125, |_| true, &mut x).unwrap();
        z.within_radius(at, 0.0125, |_| true, &mut y).unwrap();
        assert!(!x.is_empty());
        // (Squared distances of the grid are multiples of 0.01: 0.0125 keeps clear of ties.)
        // Same photons; positions re-quantised in the new blocks' frames move by at most a
        // quantisation step (extent 1.6 * 2^-32 < 1e-9); flux, direction and flags are exact.
        // Equal distances may come in another order: compare positions rounded to 1e-6.
        let key = |n: &radphoton_storage::Neighbour| n.photon.pos.map(|c| (c * 1e6).round() as i64);
        let mut px: Vec<_> = x.iter().map(key).collect();
        let mut py: Vec<_> = y.iter().map(key).collect();
        px.sort();
        py.sort();
        assert_eq!(px, py);
        assert!(y.iter().all(|n| n.photon.flux == [0.25; 3]
            && n.photon.dir == [0.0, 0.0, 1.0]
            && n.photon.flags == 1));
    }
    let o = run(
        PMAPTOOL,
        &["reencode", "--raw", "a9.cpm", "back.cpm"],
        dir.path(),
    );
    assert!(o.status.success(), "{}", output_text(&o));

    // Merge a 3000-photon map of flux 0.25 with a 1000-photon map of flux 1.0: weights
    // 3/4 and 1/4, so fluxes become 0.1875 and 0.25 and the mean is 0.203125 (exact in RGBE).
    let b = dir.path().join("b.cpm");
    make_map(&b, 1000, 1.0, 5.0, Compression::Raw);
    let o = run(PMAPTOOL, &["merge", "m.cpm", "a.cpm", "b.cpm"], dir.path());
    assert!(o.status.success(), "{}", output_text(&o));
    let m = PhotonMap::open(dir.path().join("m.cpm"), CacheOptions::default()).unwrap();
    assert_eq!(m.len(), 4000);
    assert_eq!(m.header().command_line, "pmaptool merge m.cpm a.cpm b.cpm");
    assert!(
        (m.header().average_flux_grey() - 0.203125).abs() < 1e-9,
        "{}",
        m.header().average_flux_grey()
    );
    m.verify().unwrap();

    // Maps of different types do not merge.
    let g = dir.path().join("g.gpm");
    let builder = MapBuilder::new(&g, MapKind::Global, BuildOptions::default()).unwrap();
    builder.sink().push(Photon::default());
    builder.finish().unwrap();
    let o = run(PMAPTOOL, &["merge", "x.pm", "a.cpm", "g.gpm"], dir.path());
    assert!(!o.status.success());
    assert!(
        output_text(&o).contains("g.gpm is a global map but a.cpm is a caustic map"),
        "{}",
        output_text(&o)
    );
    assert!(!dir.path().join("x.pm").exists());
}
