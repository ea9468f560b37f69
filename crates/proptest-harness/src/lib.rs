//! The one runner of the property targets. A crate's example file lists its [`Target`]s and
//! calls [`run_table`] from `main` (100 000 cases per target, or the count given as the first
//! argument, printed as a table); its test file includes that example, and [`property_tests!`]
//! makes one `#[test]` per target that calls [`check`] with the count from `PROPTEST_CASES` (or
//! the crate's default). Failures carry proptest's minimal input; nothing is persisted.

use proptest::test_runner::{Config, TestError, TestRunner};

/// A property target: its name in the table and in test failures, and a check of as many
/// generated cases as the runner it is given runs.
#[derive(Debug, Clone, Copy)]
pub struct Target {
    pub name: &'static str,
    pub check: fn(&mut TestRunner) -> Result<(), String>,
}

/// An example file's target list and its `main` ([`run_table`] over them):
/// `property_targets! { "name" => check_fn, ... }` defines `pub const TARGETS: &[Target]`.
#[macro_export]
macro_rules! property_targets {
    ($($name:literal => $check:path),* $(,)?) => {
        pub const TARGETS: &[$crate::Target] = &[$($crate::Target { name: $name, check: $check }),*];

        #[allow(dead_code)] // a test binary that includes the example has its own entry points
        fn main() {
            $crate::run_table(TARGETS)
        }
    };
}

/// A test file's `#[test]`s, one per target of `targets`, each [`check`] with `default_cases`:
/// `property_tests! { properties::TARGETS, 256; test_name => "target name", ... }`.
#[macro_export]
macro_rules! property_tests {
    ($targets:expr, $default_cases:expr; $($test:ident => $name:literal),* $(,)?) => {
        $(
            #[test]
            fn $test() {
                $crate::check($targets, $name, $default_cases);
            }
        )*
    };
}

/// Cases a long run makes per target when none are given.
pub const LONG_RUN_CASES: u32 = 100_000;

/// `PROPTEST_CASES` if set to a number, else `default`.
pub fn cases_from_env(default: u32) -> u32 {
    cases_or(std::env::var("PROPTEST_CASES").ok().as_deref(), default)
}

fn cases_or(value: Option<&str>, default: u32) -> u32 {
    value.and_then(|v| v.trim().parse().ok()).unwrap_or(default)
}

/// A runner of `cases` cases that persists no failure files.
pub fn runner(cases: u32) -> TestRunner {
    TestRunner::new(Config { cases, failure_persistence: None, ..Config::default() })
}

/// proptest's outcome as a target's: the message names the minimal failing input.
pub fn report<T: std::fmt::Debug>(r: Result<(), TestError<T>>) -> Result<(), String> {
    r.map_err(|e| e.to_string())
}

/// Runs one target with `cases` cases.
pub fn run_target(target: &Target, cases: u32) -> Result<(), String> {
    (target.check)(&mut runner(cases))
}

/// The target `name` of `targets` with `PROPTEST_CASES` cases (else `default_cases`): a panic
/// naming the target and the failing input, for a `#[test]`.
pub fn check(targets: &[Target], name: &str, default_cases: u32) {
    let target = targets.iter().find(|t| t.name == name).unwrap_or_else(|| panic!("no property target {name:?}"));
    if let Err(e) = run_target(target, cases_from_env(default_cases)) {
        panic!("{name}: {e}");
    }
}

/// An example's `main`: every target with the cases of the first argument (else
/// [`LONG_RUN_CASES`]), a table of cases, failures and wall time, and exit status 1 if any failed.
pub fn run_table(targets: &[Target]) -> ! {
    let cases = cases_or(std::env::args().nth(1).as_deref(), LONG_RUN_CASES);
    println!("{:24} {:>9} {:>8} {:>9}", "target", "cases", "failed", "wall s");
    let mut failed = 0;
    for target in targets {
        let started = std::time::Instant::now();
        let outcome = run_target(target, cases);
        let wall = started.elapsed().as_secs_f64();
        println!("{:24} {:>9} {:>8} {:>9.1}", target.name, cases, u32::from(outcome.is_err()), wall);
        if let Err(e) = outcome {
            failed += 1;
            eprintln!("{}: {e}", target.name);
        }
    }
    std::process::exit(i32::from(failed > 0));
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn below_ten(runner: &mut TestRunner) -> Result<(), String> {
        report(runner.run(&(0u32..100), |v| {
            prop_assert!(v < 10, "{v} is not below ten");
            Ok(())
        }))
    }

    fn always(runner: &mut TestRunner) -> Result<(), String> {
        report(runner.run(&any::<u8>(), |_| Ok(())))
    }

    const TARGETS: [Target; 2] = [Target { name: "below ten", check: below_ten }, Target { name: "always", check: always }];

    #[test]
    fn a_failing_target_reports_its_minimal_input() {
        let e = run_target(&TARGETS[0], 256).expect_err("most of 0..100 is not below ten");
        assert!(e.contains("10 is not below ten"), "{e}");
        assert!(run_target(&TARGETS[1], 16).is_ok());
    }

    #[test]
    fn the_case_count_comes_from_the_value_or_the_default() {
        assert_eq!((cases_or(Some("12"), 5), cases_or(Some(" 7 "), 5), cases_or(Some("many"), 5), cases_or(None, 5)), (12, 7, 5, 5));
    }

    #[test]
    #[should_panic(expected = "no property target \"nothing\"")]
    fn an_unknown_target_is_a_test_failure() {
        check(&TARGETS, "nothing", 1);
    }
}
