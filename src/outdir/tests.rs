//! Unit tests of output folders: staging, swapping, the marker and refusals.
use super::*;

#[test]
fn utc_formats_known_instants() {
    assert_eq!(utc(0), "1970-01-01T00:00:00Z");
    assert_eq!(utc(951_782_400), "2000-02-29T00:00:00Z");
    assert_eq!(utc(1_798_761_599), "2026-12-31T23:59:59Z");
}

fn write(p: &Path, text: &str) {
    std::fs::write(p, text).unwrap();
}

/// A complete output in `dir` holding `a.txt`.
fn first_output(dir: &Path) {
    let mut o = Output::claim(dir, "simulate", &[], Existing::Replace).unwrap();
    write(&o.staging().unwrap().join("a.txt"), "first");
    o.commit().unwrap();
}

#[test]
fn a_commit_replaces_only_the_previous_entries() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path().join("out");
    first_output(&dir);
    write(&dir.join("mine.txt"), "the user's");
    let mut o = Output::claim(&dir, "compare", &[], Existing::Replace).unwrap();
    write(&o.staging().unwrap().join("b.txt"), "second");
    o.commit().unwrap();
    assert!(!dir.join("a.txt").exists());
    assert_eq!(
        std::fs::read_to_string(dir.join("b.txt")).unwrap(),
        "second"
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("mine.txt")).unwrap(),
        "the user's"
    );
    let m = read_marker(&dir).unwrap().unwrap();
    assert!(m.complete && m.entries == ["b.txt"] && m.command == "compare");
    assert_eq!(m.files["b.txt"], file_sum(&dir.join("b.txt")).unwrap());
    assert_eq!(entries(&dir).unwrap().len(), 3, "no temporary entry left");
}

#[test]
fn a_failed_run_in_place_puts_the_previous_output_back() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path().join("out");
    first_output(&dir);
    let marker = std::fs::read(dir.join(MARKER)).unwrap();
    {
        let mut o = Output::claim(&dir, "run", &[], Existing::Replace).unwrap();
        o.in_place(false).unwrap();
        assert!(
            !dir.join("a.txt").exists(),
            "the previous output is moved aside"
        );
        write(&dir.join("journal.jsonl"), "partial");
        o.set_resumable();
        // Dropped without finish: the run failed.
    }
    assert_eq!(std::fs::read_to_string(dir.join("a.txt")).unwrap(), "first");
    assert!(!dir.join("journal.jsonl").exists());
    assert_eq!(std::fs::read(dir.join(MARKER)).unwrap(), marker);
    assert_eq!(entries(&dir).unwrap().len(), 2);
    // Into a new folder, a failed run that can be resumed keeps what it wrote.
    let fresh = d.path().join("fresh");
    {
        let mut o = Output::claim(&fresh, "run", &[], Existing::Replace).unwrap();
        o.in_place(false).unwrap();
        write(&fresh.join("journal.jsonl"), "partial");
        o.set_resumable();
    }
    assert!(fresh.join("journal.jsonl").is_file());
    let mut o = Output::claim(&fresh, "run", &[], Existing::Resume).unwrap();
    o.in_place(true).unwrap();
    o.finish().unwrap();
    let m = read_marker(&fresh).unwrap().unwrap();
    assert!(m.complete && m.entries == ["journal.jsonl"]);
    // … and one that failed before it could be resumed leaves nothing.
    let gone = d.path().join("gone");
    {
        let mut o = Output::claim(&gone, "run", &[], Existing::Replace).unwrap();
        o.in_place(false).unwrap();
        write(&gone.join("study.toml"), "x");
    }
    assert!(!gone.exists());
}

#[test]
fn a_finished_or_interrupted_output_is_refused_unless_replaced_or_resumed() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path().join("out");
    first_output(&dir);
    let before = std::fs::read(dir.join(MARKER)).unwrap();
    let e = Output::claim(&dir, "simulate", &[], Existing::Refuse).unwrap_err();
    assert!(
        e.message.contains("finished output of `simulate`") && e.message.contains("--replace"),
        "{e}"
    );
    assert_eq!(std::fs::read(dir.join(MARKER)).unwrap(), before);
    assert_eq!(entries(&dir).unwrap().len(), 2, "the lock is released");
    // An interrupted study: --resume or --replace.
    let run = d.path().join("run");
    {
        let mut o = Output::claim(&run, "run", &[], Existing::Refuse).unwrap();
        o.in_place(false).unwrap();
        write(&run.join("journal.jsonl"), "partial");
        o.set_resumable();
    }
    let e = Output::claim(&run, "run", &[], Existing::Refuse).unwrap_err();
    assert!(
        e.message.contains("--resume") && e.message.contains("--replace"),
        "{e}"
    );
    assert!(Output::claim(&run, "run", &[], Existing::Resume).is_ok());
    assert!(Output::claim(&run, "run", &[], Existing::Replace).is_ok());
    // A folder whose output was emptied by hand holds nothing to lose.
    std::fs::remove_file(dir.join("a.txt")).unwrap();
    assert_eq!(held(&dir).unwrap(), None);
    assert!(Output::claim(&dir, "simulate", &[], Existing::Refuse).is_ok());
}

#[test]
fn a_lock_refuses_a_second_claim_and_is_released() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path().join("out");
    let o = Output::claim(&dir, "run", &[], Existing::Replace).unwrap();
    let e = Output::claim(&dir, "simulate", &[], Existing::Replace).unwrap_err();
    assert!(
        e.message.contains("in use by another robosalmon run"),
        "{e}"
    );
    drop(o);
    assert!(
        !dir.exists(),
        "an unused new folder is removed with its lock"
    );
}

#[test]
fn a_changed_stored_table_is_refused_and_a_figure_is_not_checked() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path().join("out");
    let mut o = Output::claim(&dir, "compare", &[], Existing::Replace).unwrap();
    let s = o.staging().unwrap();
    write(&s.join("table.csv"), "1,2\n");
    write(&s.join("fig.svg"), "<svg/>");
    o.commit().unwrap();
    write(&dir.join("fig.svg"), "<svg>redrawn</svg>");
    Output::claim_existing(&dir, "report")
        .unwrap()
        .finish()
        .unwrap();
    assert_eq!(read_marker(&dir).unwrap().unwrap().command, "compare");
    write(&dir.join("table.csv"), "1,3\n");
    let e = Output::claim_existing(&dir, "report").unwrap_err();
    assert!(
        e.message.contains("changed since robosalmon wrote it"),
        "{e}"
    );
}

#[test]
fn absolute_normalises_missing_tails() {
    let d = tempfile::tempdir().unwrap();
    let a = absolute(&d.path().join("x/../y"));
    assert_eq!(a, std::fs::canonicalize(d.path()).unwrap().join("y"));
}
