//! The settings table ([`vsao::settings::SETTINGS`]) against the front ends made from it: every
//! setting is a flag of `vsao render` with the table's help, and a control of the viewer; and no
//! flag of `vsao render` sets a setting the table does not have. Python's `vsao.SETTINGS` and its
//! stub are held against the table in crates/vsao-py/tests/test_settings.py.

use std::collections::BTreeSet;
use std::process::Command;

use vsao::settings::SETTINGS;

/// The flags of `vsao render` that are not settings: the scene and camera, the outputs, the
/// method and the preset, and the sequence's frames and camera path.
const NOT_SETTINGS: [&str; 24] = [
    "size",
    "floor",
    "eye",
    "target",
    "up",
    "fov",
    "near",
    "far",
    "method",
    "preset",
    "output",
    "exr",
    "depth-out",
    "shaded",
    "stats",
    "debug",
    "debug-slice",
    "help",
    "version",
    "debug-slice-help",
    "frames-help",
    "temporal",
    "orbit",
    "sequence",
];

fn render_help() -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_vsao")).args(["render", "--help"]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).unwrap()
}

/// Every `--flag` the help lists, at the start of a line.
fn flags(help: &str) -> BTreeSet<String> {
    help.lines()
        .filter_map(|l| {
            let l = l.trim_start();
            let l = l.strip_prefix("-o, ").unwrap_or(l);
            let l = l.strip_prefix("-h, ").unwrap_or(l);
            l.strip_prefix("--").map(|rest| rest.split([' ', '=', '<']).next().unwrap_or_default().to_string())
        })
        .collect()
}

#[test]
fn every_setting_is_a_render_flag_with_the_tables_help() {
    let help = render_help();
    let listed = flags(&help);
    for entry in SETTINGS {
        assert!(listed.contains(&entry.flag()), "--{} is not a flag of vsao render", entry.flag());
        let first_words: String = entry.help.split_whitespace().take(4).collect::<Vec<_>>().join(" ");
        assert!(
            help.split_whitespace().collect::<Vec<_>>().join(" ").contains(&first_words),
            "--{}: its help is not the table's",
            entry.flag()
        );
    }
    for flag in &listed {
        let is_setting = SETTINGS.iter().any(|e| e.flag() == *flag);
        assert!(is_setting || NOT_SETTINGS.contains(&flag.as_str()), "--{flag} is a flag of vsao render that the settings table lacks");
    }
}

#[cfg(feature = "viewer")]
#[test]
fn every_setting_is_a_viewer_control() {
    let table: BTreeSet<&str> = SETTINGS.iter().map(|e| e.name()).collect();
    let viewer: BTreeSet<&str> = vsao_view::setting_controls().into_iter().collect();
    assert_eq!(table, viewer);
}

#[test]
fn a_setting_given_on_the_command_line_is_parsed_by_the_table() {
    // A value the table refuses is refused by clap with the table's words, before anything runs.
    let out = Command::new(env!("CARGO_BIN_EXE_vsao")).args(["render", "--near-field", "maybe", "-o", "-"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--near-field") && err.contains("expected on or off"), "{err}");
    assert!(out.stdout.is_empty());
}
