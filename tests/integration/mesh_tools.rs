//! `obj2mesh`, `genbox` and `xform` run as a user would, checked against RADIANCE's own
//! output in the peer suite (`ref/cab.rtm`, `ref/combined.rad`) where it is available.

use crate::common::{peer_dir, run_tool};
use radphoton::mesh;
use std::path::{Path, PathBuf};
use std::process::Command;

const OBJ2MESH: &str = env!("CARGO_BIN_EXE_obj2mesh");
const GENBOX: &str = env!("CARGO_BIN_EXE_genbox");
const XFORM: &str = env!("CARGO_BIN_EXE_xform");

/// The peer suite: beside the checkout, or one level further up (worktrees live in a
/// subdirectory beside `shared/`).
fn peer() -> Option<PathBuf> {
    peer_dir().or_else(|| {
        let root = crate::common::repo_root().canonicalize().ok()?;
        root.ancestors()
            .skip(1)
            .take(2)
            .map(|a| a.join("shared/peer/radiance-test-renders"))
            .find(|p| p.is_dir())
    })
}

fn stdout_of(out: &std::process::Output) -> String {
    assert!(
        out.status.success(),
        "failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

#[test]
fn genbox_plain_box_matches_radiance_layout() {
    let dir = tempfile::tempdir().unwrap();
    let out = stdout_of(&run_tool(GENBOX, &["wall", "b", "1", "2", "3"], dir.path()));
    let polys: Vec<&str> = out.lines().filter(|l| l.contains(" polygon ")).collect();
    assert_eq!(
        polys,
        vec![
            "wall polygon b.1540",
            "wall polygon b.4620",
            "wall polygon b.2310",
            "wall polygon b.3267",
            "wall polygon b.5137",
            "wall polygon b.6457"
        ]
    );
    // First face, exactly as RADIANCE's genbox prints it (%18.12g with tabs).
    let first: Vec<&str> = out.lines().skip(2).take(8).collect();
    let row = |x: &str, y: &str, z: &str| format!("\t{x:>18}\t{y:>18}\t{z:>18}");
    assert_eq!(
        first,
        vec![
            "wall polygon b.1540".to_string(),
            "0".into(),
            "0".into(),
            "12".into(),
            row("1", "0", "0"),
            row("1", "0", "3"),
            row("0", "0", "3"),
            row("0", "0", "0"),
        ]
    );
    assert!(out.starts_with("# genbox wall b 1 2 3\n"));
    // Inward normals: as RADIANCE's genbox, every corner swapped for the opposite one.
    let inv = stdout_of(&run_tool(
        GENBOX,
        &["wall", "b", "1", "2", "3", "-i"],
        dir.path(),
    ));
    let inv_first: Vec<&str> = inv.lines().skip(6).take(4).collect();
    assert_eq!(
        inv_first,
        vec![
            row("0", "2", "3"),
            row("0", "2", "0"),
            row("1", "2", "0"),
            row("1", "2", "3")
        ]
    );
    // Bevelled: 6 + 12 faces and 8 corner triangles; rounded: 6 faces, 12 cylinders, 8 spheres.
    let bev = stdout_of(&run_tool(
        GENBOX,
        &["m", "b", "1", "1", "1", "-b", ".1"],
        dir.path(),
    ));
    assert_eq!(bev.matches(" polygon ").count(), 26);
    let round = stdout_of(&run_tool(
        GENBOX,
        &["m", "b", "1", "1", "1", "-r", ".1"],
        dir.path(),
    ));
    assert_eq!(round.matches(" cylinder ").count(), 12);
    assert_eq!(round.matches(" sphere ").count(), 8);
    assert!(
        round.contains("m cylinder b.st\n"),
        "RADIANCE's corner letters"
    );
    let poly = run_tool(
        GENBOX,
        &["m", "b", "1", "1", "1", "-r", ".1", "-i"],
        dir.path(),
    );
    assert_eq!(
        String::from_utf8_lossy(&poly.stderr).trim(),
        "genbox: rounded edges as polygons (-r with -i or -n 32) are not yet supported"
    );
    let bad = run_tool(GENBOX, &["m", "b", "1", "x", "1"], dir.path());
    assert!(!bad.status.success());
    assert_eq!(
        String::from_utf8_lossy(&bad.stderr).trim(),
        "genbox: bad box size \"x\": expected a number"
    );
}

#[test]
fn xform_transforms_numbers_and_names() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("s.rad");
    std::fs::write(
        &scene,
        "void plastic red 0 0 5 .5 0 0 0 0\n\
         red sphere ball 0 0 4 1 0 0 .5\n\
         red polygon tri 0 0 9 0 0 0 1 0 0 0 1 0\n\
         void mesh m 1 m.rtm 0 0\n",
    )
    .unwrap();
    let out = stdout_of(&run_tool(
        XFORM,
        &["-n", "p", "-m", "blue", "-rz", "90", "-s", "2", "s.rad"],
        dir.path(),
    ));
    assert!(
        out.contains("\nvoid plastic red\n"),
        "modifiers keep names: {out}"
    );
    assert!(out.contains("\nblue sphere p.ball\n"), "{out}");
    assert!(
        out.contains("\nblue mesh p.m\n7 m.rtm -i 1 -rz 90 -s 2\n"),
        "{out}"
    );
    // Sphere (1,0,0) r .5 -> rotate 90 about z, scale 2: (0,2,0) r 1. Tolerance: %18.12g.
    let sphere = out.split("p.ball\n").nth(1).unwrap();
    let nums: Vec<f64> = sphere
        .lines()
        .nth(2)
        .unwrap()
        .split_whitespace()
        .map(|w| w.parse().unwrap())
        .collect();
    let want = [4.0, 0.0, 2.0, 0.0, 1.0];
    assert!(
        nums.iter().zip(want).all(|(a, b)| (a - b).abs() < 1e-11),
        "{nums:?}"
    );
    // Mirrored: polygon vertices come out in reverse order.
    let out = stdout_of(&run_tool(XFORM, &["-my", "s.rad"], dir.path()));
    let tri: Vec<&str> = out
        .split("tri\n")
        .nth(1)
        .unwrap()
        .lines()
        .skip(3)
        .take(3)
        .collect();
    let first: Vec<f64> = tri[0]
        .split_whitespace()
        .map(|w| w.parse().unwrap())
        .collect();
    assert_eq!(first, vec![0.0, -1.0, 0.0]);
    // Arrays name each copy and iterate the step.
    let out = stdout_of(&run_tool(
        XFORM,
        &["-a", "3", "-t", "2", "0", "0", "s.rad"],
        dir.path(),
    ));
    assert!(
        out.contains("sphere a2.ball\n0\n0\n4                  5 "),
        "{out}"
    );
    // A bad option is reported, not guessed.
    let bad = run_tool(XFORM, &["-t", "1", "2", "3", "-q", "s.rad"], dir.path());
    assert_eq!(
        String::from_utf8_lossy(&bad.stderr).trim(),
        "xform: command line error at '-q'"
    );
}

#[test]
fn obj2mesh_round_trip_and_errors() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("q.obj"),
        "v 0 0 0\nv 2 0 0\nv 2 1 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1 4//1\n",
    )
    .unwrap();
    let out = run_tool(OBJ2MESH, &["q.obj", "q.rtm"], dir.path());
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let m = mesh::read(&dir.path().join("q.rtm")).unwrap();
    assert_eq!(m.triangles.len(), 2);
    let area: f64 = m
        .triangles
        .iter()
        .map(|t| {
            let p = t.vertices.map(|i| m.vertices[i as usize].position);
            0.5 * (p[1] - p[0]).cross(p[2] - p[0]).z
        })
        .sum();
    // Quantisation error per coordinate is below size / 2^32, so area within 1e-8.
    assert!((area - 2.0).abs() < 1e-8, "{area}");
    std::fs::write(dir.path().join("bad.obj"), "v 0 0 0\nv 1 0 0\n\nf 1 2 3\n").unwrap();
    let out = run_tool(OBJ2MESH, &["bad.obj"], dir.path());
    assert!(!out.status.success());
    assert_eq!(
        String::from_utf8_lossy(&out.stderr).trim(),
        "obj2mesh: bad.obj: Wavefront syntax error near line 4: vertex index 3 in \"3\" out of \
         range (only 2 defined)"
    );
    // -a: the materials travel inside the mesh, triangles refer to them by slot.
    std::fs::write(
        dir.path().join("mats.rad"),
        "void plastic red 0 0 5 1 0 0 0 0\nvoid plastic blue 0 0 5 0 0 1 0 0\n",
    )
    .unwrap();
    std::fs::write(
        dir.path().join("two.obj"),
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nusemtl blue\nf 1 2 3\nusemtl red\nf 2 4 3\n",
    )
    .unwrap();
    let out = run_tool(
        OBJ2MESH,
        &["-a", "mats.rad", "two.obj", "two.rtm"],
        dir.path(),
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let m = mesh::read(&dir.path().join("two.rtm")).unwrap();
    assert_eq!(m.material_names, vec!["red", "blue"]);
    let mut slots: Vec<u16> = m.triangles.iter().map(|t| t.material).collect();
    slots.sort();
    assert_eq!(slots, vec![0, 1]);
    std::fs::write(
        dir.path().join("g.obj"),
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl green\nf 1 2 3\n",
    )
    .unwrap();
    let out = run_tool(OBJ2MESH, &["-a", "mats.rad", "g.obj"], dir.path());
    assert_eq!(
        String::from_utf8_lossy(&out.stderr).trim(),
        "obj2mesh: undefined modifier \"green\" (not among the mesh's included materials)"
    );
    let bytes = std::fs::read(dir.path().join("q.rtm")).unwrap();
    std::fs::write(dir.path().join("cut.rtm"), &bytes[..bytes.len() / 2]).unwrap();
    let e = mesh::read(&dir.path().join("cut.rtm"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("cut.rtm): truncated mesh file while reading"),
        "{e}"
    );
}

#[test]
fn obj2mesh_matches_radiance_cab_rtm() {
    let Some(peer) = peer() else {
        eprintln!("skipped: no peer suite");
        return;
    };
    let out = run_tool(OBJ2MESH, &["-w", "cab.obj"], &peer);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let ours = out.stdout;
    let theirs = std::fs::read(peer.join("ref/cab.rtm")).unwrap();
    // Byte for byte RADIANCE's file (its own test compares mesh files exactly).
    let first_difference = ours.iter().zip(&theirs).position(|(a, b)| a != b);
    assert_eq!(first_difference, None, "first differing byte");
    assert_eq!(ours.len(), theirs.len());
    // Reading RADIANCE's file gives what the OBJ holds, within the quantisation.
    let rad = mesh::read(&peer.join("ref/cab.rtm")).unwrap();
    let obj = mesh::obj::parse_file(&peer.join("cab.obj")).unwrap();
    assert_eq!(rad.triangles.len(), 240);
    assert_eq!(rad.vertices.len(), 206);
    let ours = mesh::read_bytes(&ours, Path::new("ours.rtm")).unwrap();
    // Triangles as corner triples, each rotated to start at its smallest corner (same
    // orientation), rounded to 1e-5 (the cube is 2.73 wide, its quantum 2.73 / 2^32 < 1e-9).
    let key = |m: &mesh::Mesh| {
        let mut v: Vec<[[i64; 3]; 3]> = m
            .triangles
            .iter()
            .map(|t| {
                let mut c = t.vertices.map(|i| {
                    let p = m.vertices[i as usize].position;
                    [0, 1, 2].map(|j| (p[j] * 1e5).round() as i64)
                });
                let k = (0..3).min_by_key(|&k| c[k]).unwrap_or(0);
                c.rotate_left(k);
                c
            })
            .collect();
        v.sort();
        v
    };
    let (kr, ko) = (key(&rad), key(&ours));
    let unmatched = kr.iter().zip(&ko).filter(|(a, b)| a != b).count();
    assert_eq!(unmatched, 0, "{unmatched} of 240 triangles differ");
    // Every stored vertex is an OBJ vertex to within the quantum (2.73 / 2^32 < 1e-9).
    for v in &rad.vertices {
        let nearest = obj
            .mesh
            .vertices
            .iter()
            .map(|o| (o.position - v.position).abs().max_element())
            .fold(f64::INFINITY, f64::min);
        assert!(
            nearest < 1e-9,
            "{} is {nearest} from any OBJ vertex",
            v.position
        );
    }
}

/// Non-empty, non-comment lines split into words, a quoted run being one word (radcompare
/// `-c#` reads them so).
fn words_by_line(text: &str) -> Vec<Vec<String>> {
    text.lines()
        .filter(|l| !l.trim().is_empty() && !l.trim_start().starts_with('#'))
        .map(split_words)
        .collect()
}

fn split_words(line: &str) -> Vec<String> {
    let mut words = Vec::new();
    let mut chars = line.chars().peekable();
    while let Some(&c) = chars.peek() {
        if c.is_whitespace() {
            chars.next();
        } else if c == '"' || c == '\'' {
            let mut w = String::from(c);
            chars.next();
            for d in chars.by_ref() {
                w.push(d);
                if d == c {
                    break;
                }
            }
            words.push(w);
        } else {
            let mut w = String::new();
            while let Some(&d) = chars.peek() {
                if d.is_whitespace() {
                    break;
                }
                w.push(d);
                chars.next();
            }
            words.push(w);
        }
    }
    words
}

/// radcompare's rule for two words: numbers within `max` relative (absolute below 1e-5),
/// anything else equal.
fn words_match(a: &str, b: &str, max: f64) -> bool {
    match (a.parse::<f64>(), b.parse::<f64>()) {
        (Ok(x), Ok(y)) => {
            let mut d2 = (x - y) * (x - y);
            let av2 = 0.25 * (x * x + 2.0 * (x * y).abs() + y * y);
            if av2 > 1e-10 {
                d2 /= av2;
            }
            d2 <= max * max
        }
        _ => a == b,
    }
}

fn lines_match(a: &[String], b: &[String]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| words_match(x, y, 0.04))
}

/// Primitives as runs of lines starting at each `modifier type identifier` header.
fn primitives(lines: &[Vec<String>]) -> Vec<&[Vec<String>]> {
    let is_header = |i: usize| {
        let l = &lines[i];
        l.len() == 3
            && l[1].parse::<f64>().is_err()
            && l[0].parse::<f64>().is_err()
            && lines
                .get(i + 1)
                .is_some_and(|n| l[1] == "alias" || n[0].parse::<i64>().is_ok())
    };
    let starts: Vec<usize> = (0..lines.len()).filter(|&i| is_header(i)).collect();
    starts
        .iter()
        .enumerate()
        .map(|(k, &s)| &lines[s..starts.get(k + 1).copied().unwrap_or(lines.len())])
        .collect()
}

fn on_path(prog: &str) -> bool {
    Command::new("sh")
        .arg("-c")
        .arg(format!("command -v {prog} >/dev/null"))
        .status()
        .is_ok_and(|s| s.success())
}

/// The peer Makefile's test-xform: `xform -f combined_scene.rad > combined.rad`, compared
/// with `radcompare "-c#" -max 0.04 ref/combined.rad combined.rad`.
#[test]
fn xform_combined_scene_matches_radiance() {
    let Some(peer) = peer() else {
        eprintln!("skipped: no peer suite");
        return;
    };
    // Our xform, genbox (and obj2mesh) first on PATH for the scene's !commands.
    let bin = Path::new(XFORM).parent().unwrap().to_path_buf();
    let mut path = vec![bin];
    path.extend(std::env::split_paths(
        &std::env::var_os("PATH").unwrap_or_default(),
    ));
    let out = Command::new(XFORM)
        .args(["-f", "combined_scene.rad"])
        .current_dir(&peer)
        .env("PATH", std::env::join_paths(path).unwrap())
        .output()
        .unwrap();
    let ours = stdout_of(&out);
    let reference = std::fs::read_to_string(peer.join("ref/combined.rad")).unwrap();
    let (a, b) = (words_by_line(&reference), words_by_line(&ours));
    // The scene also runs pkgBSDF, which is not ours (yet): with it installed the whole
    // file must match line for line. Our genprism and genrev sit beside xform.
    let others = ["pkgBSDF"];
    if others.iter().all(|p| on_path(p)) {
        assert_eq!(a.len(), b.len(), "line counts");
        for (k, (x, y)) in a.iter().zip(&b).enumerate() {
            assert!(lines_match(x, y), "line {k}: {x:?} vs {y:?}");
        }
        return;
    }
    // Otherwise every primitive we write must match RADIANCE's of the same name (k-th of
    // that name to k-th), and only the missing generator's output may be absent: 72 of 1656.
    let (pa, pb) = (primitives(&a), primitives(&b));
    let mut by_name: std::collections::HashMap<&str, Vec<&[Vec<String>]>> = Default::default();
    for p in &pa {
        by_name.entry(p[0][2].as_str()).or_default().push(p);
    }
    let mut seen: std::collections::HashMap<&str, usize> = Default::default();
    for p in &pb {
        let name = p[0][2].as_str();
        let k = seen.entry(name).or_default();
        let theirs = by_name
            .get(name)
            .and_then(|v| v.get(*k))
            .unwrap_or_else(|| panic!("{name}: not in ref/combined.rad"));
        *k += 1;
        assert!(
            theirs.len() == p.len() && theirs.iter().zip(p.iter()).all(|(x, y)| lines_match(x, y)),
            "{name}: ours {p:?}\nRADIANCE {theirs:?}"
        );
    }
    assert_eq!(pa.len(), 1656);
    if others.iter().all(|p| !on_path(p)) {
        assert_eq!(pb.len(), 1584);
    }
}
