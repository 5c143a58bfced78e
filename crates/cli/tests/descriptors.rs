//! `aneumesh idealized` by descriptors, through the binary: the descriptors measured in
//! report.json match the request, and ambiguous or inconsistent requests are refused.

use std::process::Command;

fn run(args: &[&str], out: &std::path::Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_aneumesh")).args(args).arg("--out").arg(out).output().unwrap()
}

/// Flags of a request, and three descriptors it must measure.
type DescriptorCase<'a> = (&'a [&'a str], [(&'a str, f64); 3]);

#[test]
fn measured_descriptors_match_the_request() {
    let cases: [DescriptorCase; 3] = [
        (&["--d-max", "50", "--l-aaa", "70"], [("d_max", 50.0), ("l_aaa", 70.0), ("beta", 1.0)]),
        (&["--chi", "2.5", "--gamma", "0.7", "--d-pn", "22"], [("chi", 2.5), ("gamma", 0.7), ("d_pn", 22.0)]),
        (
            &["--d-max", "45", "--l-aaa", "60", "--d-dn", "14", "--beta", "0.75", "--wall-thickness-ilt", "4"],
            [("d_dn", 14.0), ("beta", 0.75), ("l_aaa", 60.0)],
        ),
    ];
    for (i, (args, want)) in cases.iter().enumerate() {
        let out = std::env::temp_dir().join(format!("aneumesh-desc-{}-{i}", std::process::id()));
        let _ = std::fs::remove_dir_all(&out);
        let mut a = vec!["idealized", "--formats", "stl", "--volume", "tet4", "--edge-length", "2"];
        a.extend_from_slice(args);
        let r = run(&a, &out);
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        let report: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join("report.json")).unwrap()).unwrap();
        for (k, v) in want {
            let got = report["descriptors"][*k].as_f64().unwrap();
            assert!((got - v).abs() <= 0.01 * v, "{k}: {got} vs {v}");
        }
        // The volume mesh of a descriptor-built sac is as valid as any other.
        for reg in report["volume_mesh"]["regions"].as_array().unwrap() {
            assert!(reg["min_cell_volume"].as_f64().unwrap() > 0.0);
        }
    }
}

#[test]
fn ambiguous_and_inconsistent_requests_are_refused() {
    let out = std::env::temp_dir().join(format!("aneumesh-desc-bad-{}", std::process::id()));
    for (args, field) in [
        (vec!["idealized", "--d-max", "50", "--radius-dilated", "12"], "radius_dilated"),
        (vec!["idealized", "--d-max", "50", "--l-aaa", "70", "--gamma", "0.5"], "gamma"),
        (vec!["idealized", "--d-max", "15", "--d-pn", "20"], "d_max"),
        (vec!["idealized", "--beta", "1.5"], "beta"),
    ] {
        let r = run(&args, &out);
        assert_eq!(r.status.code(), Some(2), "{args:?}");
        assert!(String::from_utf8_lossy(&r.stderr).contains(field), "{args:?}: {}", String::from_utf8_lossy(&r.stderr));
        assert!(!out.exists());
    }
}
