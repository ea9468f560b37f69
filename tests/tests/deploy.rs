//! The files in deploy/ stay in step with the code.

use std::path::Path;

fn deploy(file: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../deploy").join(file)
}

#[test]
fn the_rig_config_parses_and_validates() {
    let (config, _) = pneuservo_launcher::load_config_file(&deploy("pneuservo.toml")).expect("deploy/pneuservo.toml");
    let params = pneuservo_core::params::Params::new(&config).expect("valid");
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
