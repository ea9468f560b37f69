//! The files in deploy/ stay in step with the code.

use std::path::Path;

fn deploy(file: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../deploy").join(file)
}

#[test]
fn the_rig_config_parses_and_validates() {
    let (config, _) = pneuservo_launcher::load_config_file(&deploy("pneuservo.toml")).expect("deploy/pneuservo.toml");
    let params = pneuservo_core::config::params::Params::designed(&config).expect("valid");
    assert_eq!(params.period.ns, 1_000_000);
    assert!(!params.sensors.velocity_measured, "the rig has no velocity sensor");
}

#[test]
fn the_iceoryx2_config_loads_and_gets_the_domain_prefix() {
    let c = pneuservo_interfaces::domain::iceoryx2_config("rig", Some(&deploy("iceoryx2.toml"))).expect("deploy/iceoryx2.toml");
    assert_eq!(c.global.prefix.to_string(), "rig_");
    assert!(c.global.node.cleanup_dead_nodes_on_creation);
}

#[test]
fn every_service_has_a_unit_in_the_target() {
    let target = std::fs::read_to_string(deploy("systemd/pneuservo.target")).expect("target");
    for s in ["logger", "estimator", "observer", "controller", "daq"] {
        let unit = std::fs::read_to_string(deploy(&format!("systemd/pneuservo-{s}.service"))).expect("unit");
        assert!(target.contains(&format!("pneuservo-{s}.service")), "{s} not in the target");
        assert!(unit.contains("RemoveIPC=no") && unit.contains("Restart=") && unit.contains("PartOf=pneuservo.target"), "{s}");
    }
}

#[test]
fn the_viewer_unit_starts_the_live_bridge_with_flags_it_accepts() {
    let unit = std::fs::read_to_string(deploy("systemd/pneuservo-viewer.service")).expect("viewer unit");
    assert!(unit.contains("RemoveIPC=no") && unit.contains("PartOf=pneuservo.target"));
    let target = std::fs::read_to_string(deploy("systemd/pneuservo.target")).expect("target");
    assert!(!target.contains("pneuservo-viewer"), "the viewer is started on demand, not with the set");
    let exec = unit.lines().find_map(|l| l.strip_prefix("ExecStart=")).expect("ExecStart");
    let command = exec.split("exec ").nth(1).expect("exec in the shell line").trim_end_matches('\'');
    // The shell picks the mode; any valid one stands in for it here.
    let mode = command.split('"').nth(1).expect("quoted --viewer value");
    let command = command.replace(&format!("\"{mode}\""), "save=/tmp/x.rrd");
    let args: Vec<&str> = command.split_whitespace().collect();
    assert_eq!(args.first().copied(), Some("/usr/local/bin/pneuservo-viewer"));
    <pneuservo_viewer::Cli as clap::Parser>::try_parse_from(&args).expect("the unit's flags parse");
    assert!(args.contains(&"live") && args.contains(&"/etc/pneuservo/pneuservo.toml"));
}

#[test]
fn install_sh_is_idempotent_and_its_dry_run_changes_nothing() {
    let bins = pneuservo_process_tests::bin_dir();
    if bins != pneuservo_process_tests::repo_root().join("target/release") {
        eprintln!("install.sh installs target/release; this build is {}: skipped", bins.display());
        return;
    }
    let root = pneuservo_process_tests::temp_dir("install-sh");
    let install = |extra: &[&str]| {
        let out = std::process::Command::new("sh")
            .arg("deploy/install.sh")
            .arg("--root")
            .arg(&root)
            .args(extra)
            .current_dir(pneuservo_process_tests::repo_root())
            .output()
            .expect("run install.sh");
        assert!(out.status.success(), "install.sh failed: {}", String::from_utf8_lossy(&out.stderr));
        String::from_utf8_lossy(&out.stdout).into_owned()
    };
    let dry = install(&["--dry-run"]);
    assert!(dry.contains("would run: install") && !root.join("etc").exists(), "a dry run installs nothing: {dry}");
    install(&[]);
    assert!(root.join("etc/pneuservo/pneuservo.toml").is_file() && root.join("etc/systemd/system/pneuservo-daq.service").is_file());
    let again = install(&[]);
    assert!(again.lines().all(|l| l.starts_with("up to date:") || l.starts_with("kept the rig's config")), "a second run changes nothing: {again}");
    let _ = std::fs::remove_dir_all(&root);
}

/// Without `--root` (the rig's own install), a dry run shows the `pneuservo` user being added to
/// each device group that exists, after it is created, and says which group is missing and that
/// its package must come first.
#[test]
fn install_sh_dry_run_adds_the_user_to_the_device_groups_that_exist() {
    let bins = pneuservo_process_tests::bin_dir();
    if bins != pneuservo_process_tests::repo_root().join("target/release") {
        eprintln!("install.sh installs target/release; this build is {}: skipped", bins.display());
        return;
    }
    let gid = std::process::Command::new("id").arg("-gn").output().expect("id -gn");
    let group = String::from_utf8_lossy(&gid.stdout).trim().to_string();
    let out = std::process::Command::new("sh")
        .arg("deploy/install.sh")
        .arg("--dry-run")
        .env("PNEUSERVO_DEVICE_GROUPS", format!("no-such-group-pneuservo {group}"))
        .current_dir(pneuservo_process_tests::repo_root())
        .output()
        .expect("run install.sh");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "install.sh --dry-run failed: {}{stdout}", String::from_utf8_lossy(&out.stderr));
    let missing = stdout.lines().position(|l| l.starts_with("note: group no-such-group-pneuservo does not exist") && l.contains("run install.sh again"));
    assert!(missing.is_some(), "the missing group is named: {stdout}");
    let added = stdout.lines().position(|l| l == format!("would run: usermod -a -G {group} pneuservo") || l == format!("user pneuservo is in group {group}"));
    assert!(added.is_some(), "the user joins the existing group {group}: {stdout}");
    if let Some(created) = stdout.lines().position(|l| l.starts_with("would run: useradd")) {
        assert!(created < added.unwrap_or(0), "the user is created before it joins a group: {stdout}");
    }
}

#[test]
fn every_stage_unit_restarts_on_failure_as_up_does() {
    for s in ["estimator", "observer", "controller", "viewer"] {
        let unit = std::fs::read_to_string(deploy(&format!("systemd/pneuservo-{s}.service"))).expect("unit");
        assert!(unit.contains("Restart=on-failure"), "{s}: no Restart=on-failure");
        assert!(unit.contains(&format!("StartLimitBurst={}", pneuservo_launcher::MAX_RESTARTS)), "{s}: not at most MAX_RESTARTS restarts");
    }
}

#[test]
fn every_unit_keeps_its_files_from_other_users() {
    for s in ["logger", "estimator", "observer", "controller", "daq", "plant", "viewer"] {
        let unit = std::fs::read_to_string(deploy(&format!("systemd/pneuservo-{s}.service"))).expect("unit");
        assert!(unit.contains("UMask=0027") && unit.contains("User=pneuservo") && unit.contains("Group=pneuservo"), "{s}: no UMask=0027 for the pneuservo user");
        if unit.contains("StateDirectory=") {
            assert!(unit.contains("StateDirectoryMode=0750"), "{s}: the runs directory is open to others");
        }
    }
    let logger = std::fs::read_to_string(deploy("systemd/pneuservo-logger.service")).expect("logger unit");
    assert!(logger.contains("--log-mode 640 --log-group pneuservo"), "the logger's files are not owner/group-only");
    let no_space = format!("RestartPreventExitStatus={}", pneuservo_runtime::cli::EXIT_NO_SPACE);
    assert!(logger.contains(&no_space), "a full disk would restart the logger in a loop");
}
