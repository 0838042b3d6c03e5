//! `tankseg batch` as an array-job engine runs it: six generated tanks in a manifest, run as three
//! shards at once (each told its index as Kubernetes, Slurm and the flag tell it), give what one
//! run gives; a second run does nothing; a bad scan is recorded and not retried while it is the
//! same file; a row whose settings change runs again, alone.

use std::path::{Path, PathBuf};
mod common;
use common::{ok, run, tankseg};
use std::time::{Duration, SystemTime};
use tankseg_tests::bound::output_within;

fn generate(dir: &Path, name: &str, side: &str, seed: u64, extra: &[&str]) {
    let out = dir.join(name);
    let seed = seed.to_string();
    let mut args = vec![
        "generate", "--side", side, "--points", "150000", "--seed", &seed, "--out",
    ];
    args.push(out.to_str().unwrap());
    args.extend(extra);
    ok(&args);
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap())
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// A report without its timings, which are the machine's and not the result's.
fn untimed(mut report: serde_json::Value) -> serde_json::Value {
    report.as_object_mut().unwrap().remove("timings_ms");
    report
}

fn folders(out: &Path) -> Vec<PathBuf> {
    let mut f: Vec<PathBuf> = std::fs::read_dir(out)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_dir())
        .collect();
    f.sort();
    f
}

/// A row's folder: its scan's path made a name, then 8 hex digits of where the file is.
fn row_dir(out: &Path, name: &str) -> PathBuf {
    let found: Vec<PathBuf> = folders(out)
        .into_iter()
        .filter(|p| {
            let n = p.file_name().unwrap().to_string_lossy().into_owned();
            n.strip_prefix(&format!("{name}-"))
                .is_some_and(|h| h.len() == 8 && h.chars().all(|c| c.is_ascii_hexdigit()))
        })
        .collect();
    assert_eq!(found.len(), 1, "{name} in {}: {found:?}", out.display());
    found[0].clone()
}

fn modified(path: &Path) -> SystemTime {
    std::fs::metadata(path).unwrap().modified().unwrap()
}

const DRAWING: &str = r#"{"webframe_spacing_m": "4.85", "stringer_spacings_m": "5.53, 5.53, 3.20", "stiffener_spacing_m": "0.8", "tolerance_m": "0.01"}"#;

#[test]
fn three_shards_at_once_give_what_one_run_gives_and_a_second_run_does_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let scans = d.join("scans");
    std::fs::create_dir(&scans).unwrap();
    let tanks: [(&str, &str, u64, &[&str]); 6] = [
        ("1p.ply", "port", 21, &[]),
        ("1s.ply", "starboard", 22, &["--demo-dents"]),
        ("2p.ply", "port", 23, &["--webframes", "6"]),
        ("2s.ply", "starboard", 24, &["--webframes", "4"]),
        ("3p.ply", "port", 25, &["--webframe-spacing", "5.0"]),
        ("3s.ply", "starboard", 26, &[]),
    ];
    for (name, side, seed, extra) in tanks {
        generate(&scans, name, side, seed, extra);
    }
    std::fs::write(d.join("drawing.json"), DRAWING).unwrap();
    // Paths relative to the manifest; the third row frames numbered; a quoted vessel name.
    let mut manifest =
        String::from("# the MT Sisters' cargo tanks\nscan,side,vessel,tank,drawing,frames\n");
    for (k, (name, side, _, _)) in tanks.iter().enumerate() {
        let frames = if k == 2 { "62,0.97" } else { "" };
        manifest += &format!(
            "scans/{name},{side},\"MT Sister, {}\",COT {},drawing.json,\"{frames}\"\n",
            k / 2 + 1,
            name.trim_end_matches(".ply").to_uppercase()
        );
    }
    let m = d.join("fleet.csv");
    std::fs::write(&m, manifest).unwrap();
    let (one, sharded) = (d.join("one"), d.join("sharded"));
    let said = ok(&["batch", m.to_str().unwrap(), "--out", one.to_str().unwrap()]);
    assert!(said.contains("6 done, 0 skipped"), "{said}");

    // Three shards at once, into one folder, each told its index another way.
    let base = || {
        let mut c = tankseg();
        c.args([
            "batch",
            m.to_str().unwrap(),
            "--out",
            sharded.to_str().unwrap(),
        ]);
        c
    };
    let mut k8s = base();
    k8s.args(["--shards", "3"]).env("JOB_COMPLETION_INDEX", "0");
    let mut slurm = base();
    slurm.envs([
        ("SLURM_ARRAY_TASK_ID", "2"),
        ("SLURM_ARRAY_TASK_MIN", "1"),
        ("SLURM_ARRAY_TASK_COUNT", "3"),
    ]);
    let mut flag = base();
    flag.args(["--shard", "2/3"]);
    let running: Vec<_> = [k8s, slurm, flag]
        .into_iter()
        .map(|mut c| std::thread::spawn(move || output_within(&mut c, Duration::from_secs(300))))
        .collect();
    for (k, r) in running.into_iter().enumerate() {
        let o = r.join().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "shard {k}: {err}");
        assert!(
            err.contains(&format!("shard {k}/3: 2 of the manifest's 6 rows")),
            "{err}"
        );
        assert!(
            err.contains("2 done, 0 skipped (unchanged), 0 failed"),
            "{err}"
        );
    }

    let names = |out: &Path| -> Vec<String> {
        folders(out)
            .iter()
            .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
            .collect()
    };
    let stems: Vec<String> = (names(&one).iter())
        .map(|n| n.rsplit_once('-').unwrap().0.to_string())
        .collect();
    assert_eq!(
        stems,
        [
            "scans-1p-ply",
            "scans-1s-ply",
            "scans-2p-ply",
            "scans-2s-ply",
            "scans-3p-ply",
            "scans-3s-ply"
        ]
    );
    assert_eq!(names(&sharded), names(&one));
    for (k, name) in names(&one).iter().enumerate() {
        let (a, b) = (one.join(name), sharded.join(name));
        assert_eq!(
            untimed(json(&a.join("report.json"))),
            untimed(json(&b.join("report.json"))),
            "{name}"
        );
        assert_eq!(
            std::fs::read(a.join("labels.laz")).unwrap(),
            std::fs::read(b.join("labels.laz")).unwrap(),
            "{name}'s labels"
        );
        let bundle = |p: &Path| {
            tankseg_formats::bundle::read(&std::fs::read(p.join("bundle.tankseg")).unwrap())
                .unwrap()
        };
        let (ba, bb) = (bundle(&a), bundle(&b));
        assert_eq!(untimed(ba.meta.report.clone()), untimed(bb.meta.report));
        assert_eq!((&ba.labels, &ba.instances), (&bb.labels, &bb.instances));
        // The manifest's names and drawing travel in the bundle.
        assert_eq!(ba.meta.info.vessel, format!("MT Sister, {}", k / 2 + 1));
        assert_eq!(ba.meta.cad.stringer_spacings_m, "5.53, 5.53, 3.20");
        let (sa, sb) = (json(&a.join("status.json")), json(&b.join("status.json")));
        for key in [
            "row",
            "sha256",
            "settings_sha256",
            "state",
            "side",
            "vessel",
            "tank",
        ] {
            assert_eq!(sa[key], sb[key], "{name} {key}");
        }
        assert_eq!(sa["state"], "done");
        assert_eq!(sa["row"], k + 1);
        let scan = std::fs::read(d.join("scans").join(tanks[k].0)).unwrap();
        let sha = sha2_hex(&scan);
        assert_eq!(sa["sha256"], sha, "{name}: the scan's content hash");
    }
    // The frame numbering of the third row is in its report.
    let third = json(&row_dir(&one, "scans-2p-ply").join("report.json"));
    assert_eq!(third["webframes"][0]["frame_number"], "Fr. 62");

    // A second run does nothing: every row skipped, no file touched.
    let before: Vec<(PathBuf, SystemTime)> = folders(&sharded)
        .iter()
        .flat_map(|f| {
            ["report.json", "labels.laz", "bundle.tankseg", "status.json"]
                .map(|o| (f.join(o), modified(&f.join(o))))
        })
        .collect();
    std::thread::sleep(Duration::from_millis(20));
    let said = ok(&[
        "batch",
        m.to_str().unwrap(),
        "--out",
        sharded.to_str().unwrap(),
    ]);
    assert!(
        said.contains("0 done, 6 skipped (unchanged), 0 failed"),
        "{said}"
    );
    for (p, t) in before {
        assert_eq!(modified(&p), t, "{} was written again", p.display());
    }

    // The shards' folder is one fleet table: six tanks named by their vessel and tank.
    let table = run(&["table", sharded.to_str().unwrap()]);
    let table = String::from_utf8_lossy(&table.stdout);
    let head = table.lines().next().unwrap();
    for (k, (name, ..)) in tanks.iter().enumerate() {
        let tank = format!(
            "MT Sister, {} COT {}",
            k / 2 + 1,
            name.trim_end_matches(".ply").to_uppercase()
        );
        assert!(head.contains(&tank), "{tank} not in {head}");
    }
}

fn sha2_hex(bytes: &[u8]) -> String {
    use sha2::Digest;
    sha2::Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

#[test]
fn a_bad_scan_is_recorded_and_not_retried_and_a_changed_row_runs_again_alone() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    generate(d, "good.ply", "port", 31, &[]);
    generate(d, "other.ply", "starboard", 32, &[]);
    let good = std::fs::read(d.join("good.ply")).unwrap();
    std::fs::write(d.join("cut.ply"), &good[..good.len() / 3]).unwrap();
    let m = d.join("m.csv");
    let write = |vessel: &str| {
        std::fs::write(
            &m,
            format!(
                "scan,side,vessel\ngood.ply,port,{vessel}\nother.ply,starboard,B\ncut.ply,port,C\n\
                 missing.ply,s,D\n"
            ),
        )
        .unwrap()
    };
    write("A");
    let out = d.join("out");
    let args = ["batch", m.to_str().unwrap(), "--out", out.to_str().unwrap()];
    let o = run(&args);
    let err = String::from_utf8_lossy(&o.stderr);
    // Only bad scans failed: exit 2, the code a Job's podFailurePolicy maps to FailIndex.
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("2 done, 0 skipped (unchanged), 2 failed"),
        "{err}"
    );
    let status = |row: &str| json(&row_dir(&out, row).join("status.json"));
    let cut = status("cut-ply");
    assert_eq!(
        (cut["state"].as_str(), cut["exit_code"].as_u64()),
        (Some("failed"), Some(2))
    );
    assert!(
        cut["error"].as_str().unwrap().contains("truncated"),
        "{cut}"
    );
    assert!(!row_dir(&out, "cut-ply").join("report.json").exists());
    let missing = status("missing-ply");
    assert_eq!(missing["exit_code"], 2);
    assert!(
        missing["error"].as_str().unwrap().contains("missing.ply"),
        "{missing}"
    );

    // Again: nothing runs; the bad scans are said, not retried, and the exit is still 2.
    let times: Vec<SystemTime> = ["good-ply", "other-ply", "cut-ply", "missing-ply"]
        .iter()
        .map(|r| modified(&row_dir(&out, r).join("status.json")))
        .collect();
    let o = run(&args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("0 done, 2 skipped (unchanged), 2 failed"),
        "{err}"
    );
    assert_eq!(
        err.matches("failed before (exit 2), not retried").count(),
        2,
        "{err}"
    );
    let now = |r: &str| modified(&row_dir(&out, r).join("status.json"));
    for (r, t) in ["good-ply", "other-ply", "cut-ply", "missing-ply"]
        .iter()
        .zip(&times)
    {
        assert_eq!(now(r), *t, "{r}");
    }

    // The first row renamed, the cut scan mended, the missing one dropped: those two run, alone.
    write("A renamed");
    std::fs::write(d.join("cut.ply"), &good).unwrap();
    let manifest = std::fs::read_to_string(&m).unwrap();
    std::fs::write(&m, manifest.replace("missing.ply,s,D\n", "")).unwrap();
    let said = ok(&args);
    assert!(
        said.contains("2 done, 1 skipped (unchanged), 0 failed"),
        "{said}"
    );
    assert_eq!(status("good-ply")["vessel"], "A renamed");
    assert_eq!(status("cut-ply")["state"], "done");
    assert_eq!(now("other-ply"), times[1]);
    let renamed = tankseg_formats::bundle::read(
        &std::fs::read(row_dir(&out, "good-ply").join("bundle.tankseg")).unwrap(),
    )
    .unwrap();
    assert_eq!(renamed.meta.info.vessel, "A renamed");
}

#[test]
fn a_manifest_that_cannot_be_read_says_where() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let out = d.join("out");
    for (text, said) in [
        (
            "scan,side,vesel\na.ply,port,A\n",
            "line 1: no column 'vesel'",
        ),
        ("scan,vessel\na.ply,A\n", "scan and side"),
        (
            "scan,side\na.ply,port\n./a.ply,port\n",
            "line 3: the scan ./a.ply is listed twice",
        ),
        (
            "scan,side\na.ply,left\n",
            "line 2: unknown tank side 'left'",
        ),
        ("scan,side\n", "lists no scans"),
        (
            "scan,side,vessel\na.ply,port,\"MT X\nb.ply,starboard,Y\n",
            "a quote (\") is not closed",
        ),
        ("scan,side,frames\na.ply,port,62\n", "line 2:"),
    ] {
        let m = d.join("m.csv");
        std::fs::write(&m, text).unwrap();
        let o = run(&["batch", m.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{text}: {err}");
        assert!(err.contains(said), "{text}: {err}");
    }
    // An index from the engine without the count it needs.
    let m = d.join("m.csv");
    std::fs::write(&m, "scan,side\na.ply,port\n").unwrap();
    let o = output_within(
        tankseg()
            .args(["batch", m.to_str().unwrap(), "--out", out.to_str().unwrap()])
            .env("JOB_COMPLETION_INDEX", "1"),
        Duration::from_secs(60),
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--shards N"));
}

#[test]
fn a_bad_row_fails_alone_and_two_manifests_scans_of_one_name_are_two_rows() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let out = d.join("fleet");
    for (ship, side, seed) in [("a", "port", 41), ("b", "starboard", 42)] {
        let scans = d.join(ship).join("scans");
        std::fs::create_dir_all(&scans).unwrap();
        generate(&scans, "cot.ply", side, seed, &[]);
    }
    // Ship A's manifest has a row whose side does not read: it fails, the other runs.
    let a = d.join("a/m.csv");
    std::fs::write(&a, "scan,side\nscans/cot.ply,port\nscans/other.ply,left\n").unwrap();
    let o = run(&["batch", a.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("1 done, 0 skipped (unchanged), 1 failed"),
        "{err}"
    );
    let bad = json(&row_dir(&out, "scans-other-ply").join("status.json"));
    assert!(
        bad["error"]
            .as_str()
            .unwrap()
            .contains("line 3: unknown tank side 'left'"),
        "{bad}"
    );
    // Ship B's scans/cot.ply is another file: another row folder, both in the fleet table.
    let b = d.join("b/m.csv");
    std::fs::write(&b, "scan,side\nscans/cot.ply,starboard\n").unwrap();
    ok(&["batch", b.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let cots: Vec<PathBuf> = folders(&out)
        .into_iter()
        .filter(|p| {
            p.file_name()
                .unwrap()
                .to_string_lossy()
                .starts_with("scans-cot-ply-")
        })
        .collect();
    assert_eq!(cots.len(), 2, "{cots:?}");
    let sides: Vec<String> = cots
        .iter()
        .map(|c| {
            json(&c.join("status.json"))["side"]
                .as_str()
                .unwrap()
                .to_string()
        })
        .collect();
    assert_eq!(
        sides.iter().filter(|s| *s == "port").count(),
        1,
        "{sides:?}"
    );
    // The status names the file where it is.
    let scan = json(&cots[0].join("status.json"))["scan"]
        .as_str()
        .unwrap()
        .to_string();
    assert!(
        Path::new(&scan).is_absolute() && scan.ends_with("scans/cot.ply"),
        "{scan}"
    );
}
