//! Every command that writes files says in its `--help` how to run it and what it writes.

mod common;
use common::{parallax, stdout};

#[test]
fn help_has_an_example_and_the_files_written() {
    for cmd in [
        "demo",
        "rectify",
        "disparity",
        "cloud",
        "terrain",
        "render",
        "fidelity",
        "distributed",
        "run",
        "calibrate",
    ] {
        let o = parallax(&[cmd, "--help"]);
        assert!(o.status.success(), "{cmd} --help");
        let text = stdout(&o);
        assert!(
            text.contains("Example"),
            "{cmd} --help has no example:\n{text}"
        );
        assert!(
            text.contains("Writes:"),
            "{cmd} --help does not list its files:\n{text}"
        );
    }
    let text = stdout(&parallax(&["run", "--help"]));
    for example in ["parallax run --sequence", "parallax run --bag", "--out-bag"] {
        assert!(
            text.contains(example),
            "run --help has no `{example}` example"
        );
    }
    let text = stdout(&parallax(&["fidelity", "--help"]));
    for column in ["FA =", "det_m =", "dens ="] {
        assert!(
            text.contains(column),
            "fidelity --help does not define {column}"
        );
    }
}
