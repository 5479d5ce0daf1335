use std::path::PathBuf;

use super::{ArrayJob, SlurmConfig, parse_job_id, parse_queue, shell_quote, single_script};

fn job(tasks: usize) -> ArrayJob {
    ArrayJob {
        name: "artpilot-quick-2d".into(),
        command: vec!["/opt/bin/artpilot".into(), "run".into(), "/home/a b/q.toml".into(), "--only".into()],
        tasks: (0..tasks).map(|i| format!("DDPG/seed-{i}")).collect(),
        resources: SlurmConfig {
            partition: Some("cpu".into()),
            time: Some("0:30:00".into()),
            mem: None,
            cpus_per_task: None,
        },
        log_dir: PathBuf::from("/shared/runs/q/slurm"),
    }
}

#[test]
fn the_array_script_line_by_line() {
    let want = "#!/bin/bash
#SBATCH --job-name=artpilot-quick-2d
#SBATCH --partition=cpu
#SBATCH --time=0:30:00
#SBATCH --cpus-per-task=1
#SBATCH --output=/shared/runs/q/slurm/task-%A_%a.out
#SBATCH --open-mode=append
#SBATCH --array=0-1
#SBATCH --requeue
set -eu
TASKS=(
  DDPG/seed-0
  DDPG/seed-1
)
exec /opt/bin/artpilot run '/home/a b/q.toml' --only \"${TASKS[$SLURM_ARRAY_TASK_ID]}\"
";
    assert_eq!(job(2).script(0..2), want);
}

#[test]
fn arrays_are_split_at_the_default_max_array_size() {
    assert_eq!(job(2500).chunks(), [0..1000, 1000..2000, 2000..2500]);
    assert!(job(2500).script(2000..2500).contains("#SBATCH --array=0-499\n"));
    assert!(job(2500).script(2000..2500).contains("  DDPG/seed-2000\n"));
}

#[test]
fn the_single_script_execs_its_command() {
    let s = single_script(
        "r",
        &["/x/artpilot".into(), "report".into(), "/d".into()],
        &SlurmConfig::default(),
        &PathBuf::from("/d/r.out"),
    );
    assert!(s.ends_with("set -eu\nexec /x/artpilot report /d\n"), "{s}");
    assert!(s.contains("#SBATCH --cpus-per-task=1\n#SBATCH --output=/d/r.out\n"), "{s}");
}

#[test]
fn shell_quoting() {
    assert_eq!(shell_quote("plain/path-1.toml"), "plain/path-1.toml");
    assert_eq!(shell_quote("a b"), "'a b'");
    assert_eq!(shell_quote("it's"), "'it'\\''s'");
    assert_eq!(shell_quote(""), "''");
    assert_eq!(shell_quote("$HOME"), "'$HOME'");
}

#[test]
fn config_checks_name_the_field() {
    let ok = ["30", "30:00", "1:30:00", "2-0", "2-12:00", "2-12:00:00"];
    for t in ok {
        assert_eq!(SlurmConfig { time: Some(t.into()), ..Default::default() }.check(), Ok(()), "{t}");
    }
    for t in ["", "1h", "1:2:3:4", "-5", "2-", "a:00"] {
        let e = SlurmConfig { time: Some(t.into()), ..Default::default() }.check().unwrap_err();
        assert_eq!(e.field, "time", "{t}");
    }
    for m in ["2G", "512", "100M"] {
        assert_eq!(SlurmConfig { mem: Some(m.into()), ..Default::default() }.check(), Ok(()), "{m}");
    }
    for m in ["2GB", "G", "-1", "1.5G"] {
        assert_eq!(
            SlurmConfig { mem: Some(m.into()), ..Default::default() }.check().unwrap_err().field,
            "mem",
            "{m}"
        );
    }
    assert_eq!(
        SlurmConfig { partition: Some("a b".into()), ..Default::default() }.check().unwrap_err().field,
        "partition"
    );
    assert_eq!(
        SlurmConfig { cpus_per_task: Some(0), ..Default::default() }.check().unwrap_err().field,
        "cpus_per_task"
    );
    let e = SlurmConfig { time: Some("1h".into()), ..Default::default() }.check().unwrap_err();
    assert!(e.to_string().starts_with("time = \"1h\": a Slurm time"), "{e}");
}

#[test]
fn flags_override_the_config() {
    let cfg: SlurmConfig =
        toml::from_str("partition = \"long\"\ntime = \"10:00\"\ncpus_per_task = 2").unwrap();
    let flags = SlurmConfig { time: Some("20:00".into()), mem: Some("1G".into()), ..Default::default() };
    let m = cfg.overridden_by(&flags);
    assert_eq!(
        m,
        SlurmConfig {
            partition: Some("long".into()),
            time: Some("20:00".into()),
            mem: Some("1G".into()),
            cpus_per_task: Some(2)
        }
    );
    assert!(toml::from_str::<SlurmConfig>("partiton = \"x\"").is_err());
}

#[test]
fn sbatch_and_squeue_output() {
    assert_eq!(parse_job_id("1234\n").unwrap(), "1234");
    assert_eq!(parse_job_id("1234;cluster\n").unwrap(), "1234");
    assert!(parse_job_id("Submitted batch job 12").is_err());
    let q = parse_queue("17|3|RUNNING|node1\n17|4|PENDING|(Resources)\n18|N/A|PENDING|(Dependency)\n");
    assert_eq!(q.len(), 3);
    assert_eq!((q[0].job.as_str(), q[0].index, q[0].state.as_str()), ("17", Some(3), "RUNNING"));
    assert_eq!(q[2].index, None);
    assert_eq!(q[1].where_or_why, "(Resources)");
}

#[test]
fn queued_tasks_are_named_by_their_labels() {
    use crate::submission::{Submission, Submissions};
    let subs = Submissions {
        submissions: vec![Submission {
            arrays: vec![("41".into(), vec!["A/seed-1".into(), "A/seed-2".into()])],
            report: "42".into(),
        }],
    };
    let q = parse_queue(
        "41|1|RUNNING|node7\n41|0|PENDING|Resources\n42|N/A|PENDING|Dependency\n99|0|RUNNING|x\n",
    );
    let m = subs.labels_of(&q);
    assert_eq!(m.len(), 2, "{m:?}");
    assert_eq!(m["A/seed-2"], "running on node7 (job 41_1)");
    assert_eq!(m["A/seed-1"], "pending Resources (job 41_0)");
}

#[test]
fn a_submission_has_one_script_per_array_and_one_after_them() {
    use crate::submission::{AfterJob, scripts};
    let job = ArrayJob {
        name: "x".into(),
        command: vec!["/bin/echo".into()],
        tasks: (0..2500).map(|i| format!("t{i}")).collect(),
        resources: SlurmConfig::default(),
        log_dir: "/d/slurm".into(),
    };
    let after = AfterJob {
        name: "x-report".into(),
        command: vec!["/bin/true".into()],
        resources: SlurmConfig::default(),
    };
    let s = scripts(&job, &after);
    let names: Vec<String> = s.iter().map(|(p, _)| p.display().to_string()).collect();
    assert_eq!(
        names,
        [
            "/d/slurm/array-0.sbatch",
            "/d/slurm/array-1.sbatch",
            "/d/slurm/array-2.sbatch",
            "/d/slurm/report.sbatch"
        ]
    );
    assert!(s[2].1.contains("#SBATCH --array=0-499\n"), "{}", s[2].1);
    assert!(s[3].1.contains("exec /bin/true\n") && s[3].1.contains("--output=/d/slurm/report-%j.out"));
}

#[test]
fn submissions_round_trip_and_a_missing_record_is_empty() {
    use crate::submission::{Submission, Submissions};
    let dir = std::env::temp_dir().join(format!("slurm-array-subs-{}", std::process::id()));
    assert_eq!(Submissions::read(&dir).unwrap(), Submissions::default());
    std::fs::create_dir_all(dir.join("slurm")).unwrap();
    std::fs::write(dir.join("slurm/jobs.json"), "{\"submissions\": 3}").unwrap();
    let e = Submissions::read(&dir).unwrap_err().to_string();
    assert!(e.contains("jobs.json") && e.contains("invalid type"), "{e}");
    let s = Submissions {
        submissions: vec![Submission { arrays: vec![("7".into(), vec!["a".into()])], report: "8".into() }],
    };
    std::fs::write(dir.join("slurm/jobs.json"), serde_json::to_string(&s).unwrap()).unwrap();
    assert_eq!(Submissions::read(&dir).unwrap(), s);
    assert_eq!(s.array_ids(), ["7"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_dry_run_or_no_tasks_submits_nothing_and_writes_nothing() {
    use crate::SlurmError;
    use crate::submission::{Request, submit};
    let dir = std::env::temp_dir().join(format!("slurm-array-dry-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let req = Request {
        name: "artpilot-x".into(),
        command: vec!["/bin/artpilot".into(), "run".into(), "/x.toml".into(), "--only".into()],
        tasks: vec!["DDPG/seed-0".into(), "DDPG/seed-1".into()],
        after: vec!["/bin/artpilot".into(), "report".into(), "/out/x".into()],
        resources: SlurmConfig { cpus_per_task: Some(4), ..Default::default() },
        dry_run: true,
    };
    let not_ready = || -> Result<(), SlurmError> { panic!("nothing is prepared for a dry run") };
    let o = submit(&dir, req.clone(), not_ready).unwrap();
    assert_eq!((o.tasks.len(), o.submitted), (2, None));
    let names: Vec<PathBuf> = o.scripts.iter().map(|(p, _)| p.clone()).collect();
    assert_eq!(names, [dir.join("slurm/array-0.sbatch"), dir.join("slurm/report.sbatch")]);
    let (array, report) = (&o.scripts[0].1, &o.scripts[1].1);
    assert!(
        array.contains("#SBATCH --array=0-1\n") && array.contains("#SBATCH --cpus-per-task=4\n"),
        "{array}"
    );
    // The report job runs on one CPU, after the array, under the array's name.
    assert!(report.contains("#SBATCH --job-name=artpilot-x-report\n"), "{report}");
    assert!(
        report.contains("#SBATCH --cpus-per-task=1\n") && report.contains("exec /bin/artpilot report /out/x"),
        "{report}"
    );
    let none = Request { tasks: Vec::new(), dry_run: false, ..req };
    assert_eq!(submit(&dir, none, not_ready).unwrap().submitted, None);
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0, "nothing written");
}
