//! The case framework end to end on small cases: an interrupted and resumed run gives the
//! same output folder byte for byte as an uninterrupted one (wall-clock fields excepted),
//! a failed or interrupted run leaves earlier results intact, damaged or foreign
//! checkpoints are refused with the reason, and the peg trials resume the same way.

use cases::framework::{self, Mode, RunError, RunOptions, System};
use cases::systems::chute::PeriodicChute;
use cases::systems::pegs::PegSeparator;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A tiny chute: 0.6 s of flow in 3 windows of 10 samples, a checkpoint every window,
/// VTK every window, no fit (the analysis is the plots and the summary).
const CHUTE: &str = include_str!("data/tiny_chute.toml");

/// Four short peg trials.
fn pegs_case() -> String {
    cases::systems::pegs::PEGS_TOML
        .replace("length = 0.208", "length = 0.03")
        .replace("\ntrials = 200", "\ntrials = 4")
        .replace("walk_trials = 20000", "walk_trials = 2000")
}

fn opts(out: &Path, mode: Mode, stop: Option<u64>) -> RunOptions {
    RunOptions {
        out: out.to_path_buf(),
        mode,
        progress: false,
        stop_after: stop,
    }
}

/// Every file under `dir` by relative path; the wall-clock fields of the summaries are
/// blanked, the checkpoint (it carries the wall time in its recorder) left out.
fn tree(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    fn walk(root: &Path, d: &Path, out: &mut BTreeMap<PathBuf, Vec<u8>>) {
        for e in std::fs::read_dir(d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(root, &p, out);
                continue;
            }
            let rel = p.strip_prefix(root).unwrap().to_path_buf();
            let name = rel.file_name().unwrap().to_string_lossy().into_owned();
            let mut bytes = std::fs::read(&p).unwrap();
            if name == "checkpoint.bin" {
                continue;
            }
            if name == "summary.json" {
                let mut v: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
                for k in ["dem_wall_s", "analysis_wall_s"] {
                    if let Some(x) = v["run"].get_mut(k) {
                        *x = serde_json::Value::Null;
                    }
                }
                bytes = serde_json::to_vec(&v).unwrap();
            }
            if name == "summary.txt" {
                let t = String::from_utf8(bytes).unwrap();
                let kept: Vec<&str> = t.lines().filter(|l| !l.contains("wall time")).collect();
                bytes = kept.join("\n").into_bytes();
            }
            out.insert(rel, bytes);
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

#[test]
fn interrupted_chute_resumes_to_the_same_folder_and_failures_keep_results() {
    let case = PeriodicChute::parse(CHUTE, Path::new("tiny.toml")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let full = framework::run::<PeriodicChute>(&case, CHUTE, &opts(&a, Mode::Fresh, None)).unwrap();
    assert!(full.complete() && a.join("summary.json").is_file());
    // stopped after 13 samples: it goes on to the end of the window (20) to checkpoint
    let part =
        framework::run::<PeriodicChute>(&case, CHUTE, &opts(&b, Mode::Fresh, Some(13))).unwrap();
    assert!(!part.complete());
    assert_eq!(part.current.as_ref().unwrap().windows_done, 2);
    assert!(!b.exists(), "an interrupted run leaves OUT alone");
    let partial = dir.path().join("b.partial");
    assert!(partial.join("checkpoint.bin").is_file());
    // a fresh run refuses the interrupted one, a resume continues it
    let e =
        framework::run::<PeriodicChute>(&case, CHUTE, &opts(&b, Mode::Fresh, None)).unwrap_err();
    assert!(e.is_usage() && e.to_string().contains("--resume"), "{e}");
    framework::run::<PeriodicChute>(&case, CHUTE, &opts(&b, Mode::Resume, None)).unwrap();
    assert!(!partial.exists());
    let (ta, tb) = (tree(&a), tree(&b));
    assert_eq!(
        ta.keys().collect::<Vec<_>>(),
        tb.keys().collect::<Vec<_>>(),
        "same files"
    );
    for (k, v) in &ta {
        assert!(v == &tb[k], "{} differs after resume", k.display());
    }
    assert!(ta.contains_key(Path::new("dataset/profiles.csv")));
    assert!(ta.contains_key(Path::new("vtk/particles_000003.vtp")));

    // a fresh run into the finished folder is refused, results untouched
    let before = tree(&a);
    let e =
        framework::run::<PeriodicChute>(&case, CHUTE, &opts(&a, Mode::Fresh, None)).unwrap_err();
    assert!(e.is_usage() && e.to_string().contains("--force"), "{e}");
    // --force that is interrupted leaves the earlier results and their case file intact
    let other = CHUTE.replace("seed = 11", "seed = 12");
    let oc = PeriodicChute::parse(&other, Path::new("o.toml")).unwrap();
    framework::run::<PeriodicChute>(&oc, &other, &opts(&a, Mode::Force, Some(5))).unwrap();
    assert_eq!(tree(&a), before);
    assert_eq!(std::fs::read_to_string(a.join("case.toml")).unwrap(), CHUTE);
    // a resume with another case fails, and leaves them intact too
    std::fs::remove_dir_all(dir.path().join("a.partial")).unwrap();
    let e =
        framework::run::<PeriodicChute>(&oc, &other, &opts(&a, Mode::Resume, None)).unwrap_err();
    assert!(
        e.to_string().contains("different case") && e.to_string().contains("seed"),
        "{e}"
    );
    assert_eq!(tree(&a), before);
    assert!(!dir.path().join("a.partial").exists());
    // resuming the finished run redoes only the analysis: the same folder
    framework::run::<PeriodicChute>(&case, CHUTE, &opts(&a, Mode::Resume, None)).unwrap();
    assert_eq!(tree(&a), before);
}

#[test]
fn damaged_or_foreign_checkpoints_are_refused_with_the_reason() {
    let text = pegs_case();
    let case = PegSeparator::parse(&text, Path::new("pegs.toml")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("p");
    framework::run::<PegSeparator>(&case, &text, &opts(&out, Mode::Fresh, Some(2))).unwrap();
    let ck = dir.path().join("p.partial").join("checkpoint.bin");
    let good = std::fs::read(&ck).unwrap();
    let resume = || framework::run::<PegSeparator>(&case, &text, &opts(&out, Mode::Resume, None));
    // one byte flipped in the recorder part: the checksum says so
    let mut bad = good.clone();
    let k = bad.len() - 10;
    bad[k] ^= 1;
    std::fs::write(&ck, &bad).unwrap();
    let e = resume().unwrap_err().to_string();
    assert!(e.contains("checksum"), "{e}");
    // another format version
    let mut bad = good.clone();
    bad[16] = 9;
    std::fs::write(&ck, &bad).unwrap();
    let e = resume().unwrap_err().to_string();
    assert!(e.contains("format version 9, this build reads 1"), "{e}");
    // a damaged length of the recorder part near 2^64, checksum re-summed (it wrapped
    // the bounds check before: a panic or a slice past the end)
    let mut bad = good.clone();
    bad[36..44].copy_from_slice(&(u64::MAX - 3).to_le_bytes());
    let sum = dem::checkpoint::fnv1a(&bad[36..]);
    bad[28..36].copy_from_slice(&sum.to_le_bytes());
    std::fs::write(&ck, &bad).unwrap();
    let e = resume().unwrap_err().to_string();
    assert!(e.contains("truncated: the recorder part claims"), "{e}");
    // a file of the engine alone, or of the former chute format
    std::fs::write(&ck, b"SFCHUTE1........").unwrap();
    let e = resume().unwrap_err().to_string();
    assert!(e.contains("not a segflow case checkpoint"), "{e}");
    // the checkpoint of another system
    let chute_dir = dir.path().join("c");
    let chute = PeriodicChute::parse(CHUTE, Path::new("tiny.toml")).unwrap();
    framework::run::<PeriodicChute>(&chute, CHUTE, &opts(&chute_dir, Mode::Fresh, Some(1)))
        .unwrap();
    std::fs::copy(dir.path().join("c.partial").join("checkpoint.bin"), &ck).unwrap();
    let e = resume().unwrap_err();
    assert!(matches!(e, RunError::Resume { .. }), "{e}");
    // the good one resumes
    std::fs::write(&ck, &good).unwrap();
    let done = resume().unwrap();
    assert!(done.complete());
}

#[test]
fn peg_trials_resume_to_the_same_trials() {
    let text = pegs_case();
    let case = PegSeparator::parse(&text, Path::new("pegs.toml")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let full = framework::run::<PegSeparator>(&case, &text, &opts(&a, Mode::Fresh, None)).unwrap();
    let part =
        framework::run::<PegSeparator>(&case, &text, &opts(&b, Mode::Fresh, Some(3))).unwrap();
    assert_eq!(part.finished.len(), 3);
    framework::run::<PegSeparator>(&case, &text, &opts(&b, Mode::Resume, None)).unwrap();
    assert_eq!(tree(&a), tree(&b));
    // the trials are those of the engine's own loop
    let trials: Vec<_> = full.summary.unwrap().trials;
    assert_eq!(trials, case.case.run(4, case.seed).unwrap());
}
