//! Two RADIANCE Classic behaviours through the programs: the view's aft plane (`-va`)
//! clips the whole straight path of a view ray, through transmitting surfaces too (RADIANCE
//! gives straight and refracted children the rest of `rmax`); and rtrace answers a program
//! that feeds it rays one at a time before its input ends (`-x 1`, zero directions).

use crate::common::scene_octree;
use radphoton::picture::Picture;
use std::io::{BufRead, BufReader, Write};
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::Duration;

const RPICT: &str = env!("CARGO_BIN_EXE_rpict");
const RTRACE: &str = env!("CARGO_BIN_EXE_rtrace");

/// A clear pane (trans, all straight transmission) at y = 1 in front of a glowing wall
/// (radiance 2) at y = 3, and a plastic floor nowhere in view.
const PANE: &str = "void trans clear 0 0 7 1 1 1 0 0 1 1\n\
    clear polygon pane 0 0 12 -50 1 -50 -50 1 50 50 1 50 50 1 -50\n\
    void glow two 0 0 4 2 2 2 0\n\
    two polygon far 0 0 12 -200 3 -200 200 3 -200 200 3 200 -200 3 200\n";

#[test]
fn aft_plane_clips_rays_transmitted_straight_through() {
    let (dir, _) = scene_octree(PANE);
    let view = [
        "-vp", "0", "0", "0", "-vd", "0", "1", "0", "-vu", "0", "0", "1", "-vh", "30", "-vv", "30",
        "-x", "9", "-y", "9", "-ps", "1", "-ab", "0",
    ];
    // The wall lies 3 along the middle ray: past an aft plane at 2 (black), before one at 4
    // and with none (its radiance, through the clear pane). RGBE rounding: 1/128 relative.
    for (aft, want) in [(Some("2"), 0.0), (Some("4"), 2.0), (None, 2.0)] {
        let mut args = view.to_vec();
        if let Some(a) = aft {
            args.extend_from_slice(&["-va", a]);
        }
        args.extend_from_slice(&["-o", "pane.hdr", "scene.oct"]);
        let out = crate::common::run_tool(RPICT, &args, dir.path());
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let pic = Picture::read(dir.path().join("pane.hdr")).unwrap();
        let v = pic.pixel(4, 4)[0] as f64;
        assert!(
            (v - want).abs() <= want / 128.0 + 1e-9,
            "-va {aft:?}: got {v}, want {want}"
        );
    }
}

/// Starts rtrace on `oct` with `args`; returns the child, its stdin, and a channel of its
/// output lines (read on a thread, so the test can wait with a timeout).
fn start_rtrace(
    dir: &std::path::Path,
    args: &[&str],
) -> (
    std::process::Child,
    std::process::ChildStdin,
    mpsc::Receiver<String>,
) {
    let mut child = Command::new(RTRACE)
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("rtrace starts");
    let stdin = child.stdin.take().unwrap();
    let stdout = child.stdout.take().unwrap();
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines() {
            let Ok(line) = line else { break };
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    (child, stdin, rx)
}

/// Generous: a debug build on a loaded machine traces one -ab 0 ray in milliseconds.
const WAIT: Duration = Duration::from_secs(30);

#[test]
fn rtrace_answers_each_ray_before_input_ends() {
    let (dir, _) = scene_octree(PANE);
    let ray = b"0 0 0 0 1 0\n";
    // -x 1: every ray is flushed; each answer comes while stdin is still open.
    let (mut child, mut stdin, rx) = start_rtrace(dir.path(), &["-h", "-x", "1", "scene.oct"]);
    for i in 0..3 {
        stdin.write_all(ray).unwrap();
        stdin.flush().unwrap();
        let line = rx
            .recv_timeout(WAIT)
            .unwrap_or_else(|_| panic!("no answer to ray {i} with -x 1"));
        let v: f64 = line.split_whitespace().next().unwrap().parse().unwrap();
        assert!((v - 2.0).abs() < 1e-6, "ray {i}: {line}");
    }
    drop(stdin);
    assert!(child.wait().unwrap().success());

    // Default -x 0: nothing is flushed until a zero direction asks for it, which also
    // writes its empty record; a zero direction with nothing new to flush writes its
    // record without a flush.
    let (mut child, mut stdin, rx) = start_rtrace(dir.path(), &["-h", "scene.oct"]);
    stdin.write_all(ray).unwrap();
    stdin.flush().unwrap();
    assert!(
        rx.recv_timeout(Duration::from_millis(1500)).is_err(),
        "-x 0 flushed without being asked"
    );
    stdin.write_all(b"0 0 0 0 0 0\n").unwrap();
    stdin.flush().unwrap();
    let first = rx.recv_timeout(WAIT).expect("the zero direction flushes");
    assert!(first.starts_with("2.0"), "{first}");
    let empty = rx.recv_timeout(WAIT).expect("the empty record");
    assert!(empty.starts_with("0.0"), "{empty}");
    drop(stdin);
    assert!(child.wait().unwrap().success());

    // -x 2 -y 0: a flush every second ray.
    let (mut child, mut stdin, rx) =
        start_rtrace(dir.path(), &["-h", "-x", "2", "-y", "0", "scene.oct"]);
    stdin.write_all(ray).unwrap();
    stdin.flush().unwrap();
    assert!(rx.recv_timeout(Duration::from_millis(1500)).is_err());
    stdin.write_all(ray).unwrap();
    stdin.flush().unwrap();
    for i in 0..2 {
        rx.recv_timeout(WAIT)
            .unwrap_or_else(|_| panic!("-x 2: line {i} after the second ray"));
    }
    drop(stdin);
    assert!(child.wait().unwrap().success());
}
