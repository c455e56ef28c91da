use super::*;
use crate::render::analytic::AnalyticTracer;

fn run_on(input: &[u8], opts: &RtraceOptions) -> Result<(Vec<u8>, RtraceStats), RtraceError> {
    let tracer = AnalyticTracer::default();
    let mut out = Vec::new();
    let stats = run(&tracer, opts, input, &mut out)?;
    Ok((out, stats))
}

fn ascii(input: &str, spec: &str) -> String {
    let opts = RtraceOptions {
        spec: OutputSpec::parse(spec).unwrap(),
        ..RtraceOptions::default()
    };
    String::from_utf8(run_on(input.as_bytes(), &opts).unwrap().0).unwrap()
}

#[test]
fn value_is_printed_as_radiance_does() {
    // Straight up: sky radiance (1.2, 1.1, 1.0), `%e` and a tab each, newline per ray.
    assert_eq!(
        ascii("0 0 1 0 0 1\n", "v"),
        "1.200000e+00\t1.100000e+00\t1.000000e+00\t\n"
    );
}

#[test]
fn every_output_letter_on_a_hit() {
    // From (0.5, 0.25, 2) straight down onto the ground at distance 2.
    let line = ascii("0.5 0.25 2 0 0 -3", "odvVwWlLcpnNsmM~");
    let f: Vec<&str> = line.trim_end_matches('\n').split('\t').collect();
    let want = [
        "5.000000e-01",
        "2.500000e-01",
        "2.000000e+00", // o
        "0.000000e+00",
        "0.000000e+00",
        "-1.000000e+00", // d (normalised)
        "1.000000e-01",
        "1.000000e-01",
        "1.000000e-01", // v (checker square 0)
        "1.000000e-01",
        "1.000000e-01",
        "1.000000e-01", // V = W v
        "1.000000e+00", // w
        "1.000000e+00",
        "1.000000e+00",
        "1.000000e+00", // W
        "2.000000e+00", // l
        "2.000000e+00", // L
        "5.000000e-01",
        "2.500000e-01", // c
        "5.000000e-01",
        "2.500000e-01",
        "0.000000e+00", // p
        "0.000000e+00",
        "0.000000e+00",
        "1.000000e+00", // n
        "0.000000e+00",
        "0.000000e+00",
        "1.000000e+00", // N
        "ground",
        "grey",
        "grey",
        "~",
        "",
    ];
    assert_eq!(f, want);
}

#[test]
fn misses_print_radiance_placeholders() {
    let line = ascii("0 0 1 0 0 1", "lLpsm");
    assert_eq!(
        line,
        "1.000000e+10\t1.000000e+10\t0.000000e+00\t0.000000e+00\t0.000000e+00\t*\t*\t\n"
    );
}

#[test]
fn zero_direction_gives_an_empty_record() {
    let out = ascii("0 0 1 0 0 1\n1 2 3 0 0 0\n", "ov");
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 2);
    assert_eq!(lines[1], ["0.000000e+00"; 6].join("\t") + "\t");
}

#[test]
fn binary_formats_round_trip() {
    let mut input = Vec::new();
    for v in [0.5f64, 0.25, 2.0, 0.0, 0.0, -1.0] {
        input.extend_from_slice(&v.to_ne_bytes());
    }
    let opts = RtraceOptions {
        input: InputFormat::Double,
        output: OutputFormat::Float,
        spec: OutputSpec::parse("Lv").unwrap(),
        ..RtraceOptions::default()
    };
    let (out, stats) = run_on(&input, &opts).unwrap();
    assert_eq!(stats.traced, 1);
    let vals: Vec<f32> = out
        .chunks_exact(4)
        .map(|c| f32::from_ne_bytes(c.try_into().unwrap()))
        .collect();
    assert_eq!(vals, vec![2.0, 0.1, 0.1, 0.1]);

    let mut input = Vec::new();
    for v in [0.5f32, 0.25, 2.0, 0.0, 0.0, -1.0] {
        input.extend_from_slice(&v.to_ne_bytes());
    }
    let opts = RtraceOptions {
        input: InputFormat::Float,
        output: OutputFormat::Double,
        spec: OutputSpec::parse("p").unwrap(),
        ..RtraceOptions::default()
    };
    let (out, _) = run_on(&input, &opts).unwrap();
    assert_eq!(out.len(), 24);
    assert_eq!(f64::from_ne_bytes(out[..8].try_into().unwrap()), 0.5);
}

#[test]
fn partial_binary_ray_is_an_error() {
    let input = [0u8; 30];
    let opts = RtraceOptions {
        input: InputFormat::Float,
        ..RtraceOptions::default()
    };
    let e = run_on(&input, &opts).unwrap_err().to_string();
    assert!(e.contains("ray 2") && e.contains("6 of 24 bytes"), "{e}");
}

#[test]
fn malformed_ascii_names_the_line() {
    let opts = RtraceOptions::default();
    let e = run_on(b"0 0 1 0 0 1\n0 0 1\n0 x 1\n", &opts)
        .unwrap_err()
        .to_string();
    assert_eq!(e, "input line 3: bad ray value \"x\" (expected a number)");
    let e = run_on(b"0 0 1 0 0 1\n0 0 1\n", &opts)
        .unwrap_err()
        .to_string();
    assert!(e.contains("line 2") && e.contains("3 of 6"), "{e}");
    // A ray may span lines, as RADIANCE reads words.
    assert_eq!(ascii("0 0 1\n0 0 1\n", "v").lines().count(), 1);
}

#[test]
fn y_resolution_stops_and_reports_short_input() {
    let opts = RtraceOptions {
        xres: 2,
        yres: 1,
        ..RtraceOptions::default()
    };
    let (out, stats) = run_on(b"0 0 1 0 0 1 0 0 1 0 0 1 0 0 1 0 0 1", &opts).unwrap();
    let text = String::from_utf8(out).unwrap();
    assert!(text.starts_with("-Y 1 +X 2\n"), "{text}");
    assert_eq!(stats.records, 2);
    let e = run_on(b"0 0 1 0 0 1", &opts).unwrap_err().to_string();
    assert!(e.contains("unexpected EOF"), "{e}");
}

#[test]
fn color_output_needs_value_only() {
    let opts = RtraceOptions {
        output: OutputFormat::Color,
        spec: OutputSpec::parse("vL").unwrap(),
        ..RtraceOptions::default()
    };
    assert!(matches!(
        run_on(b"", &opts),
        Err(RtraceError::ColorNeedsValue)
    ));
    let opts = RtraceOptions {
        output: OutputFormat::Color,
        ..RtraceOptions::default()
    };
    let (out, _) = run_on(b"0 0 1 0 0 1", &opts).unwrap();
    assert_eq!(out, to_rgbe([1.2, 1.1, 1.0]).to_vec());
}

#[test]
fn unsupported_letters_are_named() {
    let spec = OutputSpec::parse("vrxRX").unwrap();
    assert_eq!(
        spec.fields,
        [
            OutputField::Value,
            OutputField::Mirrored,
            OutputField::Unmirrored,
            OutputField::MirroredLength,
            OutputField::UnmirroredLength
        ]
    );
    assert!(matches!(
        OutputSpec::parse("~t"),
        Err(RtraceError::TraceMode('t'))
    ));
    assert!(matches!(
        OutputSpec::parse("q"),
        Err(RtraceError::UnknownOutput('q'))
    ));
}

#[test]
fn sensor_irradiance_uses_point_and_normal() {
    let opts = RtraceOptions {
        sensor_irradiance: true,
        spec: OutputSpec::parse("v").unwrap(),
        ..RtraceOptions::default()
    };
    let (out, _) = run_on(b"3 4 0 0 0 2\n", &opts).unwrap();
    let v: Vec<f64> = String::from_utf8(out)
        .unwrap()
        .split_whitespace()
        .map(|w| w.parse().unwrap())
        .collect();
    // Upward sensor under the analytic sky: pi * (0.2, 0.3, 0.6), to %e's 7 digits.
    let pi = std::f64::consts::PI;
    for (got, want) in v.iter().zip([0.2 * pi, 0.3 * pi, 0.6 * pi]) {
        assert!((got - want).abs() < 1e-6 * want, "{got} vs {want}");
    }
}

#[test]
fn order_and_values_do_not_depend_on_threads_or_chunks() {
    let tracer = AnalyticTracer {
        noise: 0.1,
        ..AnalyticTracer::default()
    };
    let mut input = String::new();
    for i in 0..500 {
        let a = i as f64 * 0.01;
        input.push_str(&format!("{a} 0 1 {} {} -0.5\n", a.cos(), a.sin()));
    }
    let go = |threads: usize, chunk: usize| {
        let opts = RtraceOptions {
            chunk,
            spec: OutputSpec::parse("ov").unwrap(),
            ..RtraceOptions::default()
        };
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let mut out = Vec::new();
        pool.install(|| run(&tracer, &opts, input.as_bytes(), &mut out))
            .unwrap();
        out
    };
    let one = go(1, 4096);
    assert_eq!(String::from_utf8_lossy(&one).lines().count(), 500);
    assert_eq!(one, go(2, 7));
}

#[test]
fn header_is_radiance_shaped() {
    let h = header_text(
        &[
            "#?RADIANCE".into(),
            "oconv a.rad".into(),
            "FORMAT=Radiance_octree".into(),
        ],
        &["rtrace".into(), "-h+".into()],
        "radphoton 0.1",
        std::time::UNIX_EPOCH,
        OutputFormat::Ascii,
    );
    assert_eq!(
        h,
        "#?RADIANCE\noconv a.rad\nrtrace -h+\nSOFTWARE= radphoton 0.1\n\
         CAPDATE= 1970:01:01 00:00:00\nGMT= 1970:01:01 00:00:00\nFORMAT=ascii\n\n"
    );
}
