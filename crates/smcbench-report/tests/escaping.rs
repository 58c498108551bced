//! Issue 22, class 6: user text reaches the figures and the report only escaped. Every
//! figure and the report page are rendered for a scenario name holding each C0 control, DEL,
//! a C1 control, a non-character and the markup breakers (`<!--<script>`, `]]>`, `&`, `"`,
//! `'`); every SVG must parse as XML, with the name's text preserved up to the documented
//! stand-ins (`smcbench_report::escape`).

use std::sync::OnceLock;

use smcbench_analysis::compare::{compare, CompareOptions};
use smcbench_analysis::Comparison;
use smcbench_report::escape::{replacement, visible};
use smcbench_report::figures::{self, RunView};
use smcbench_report::plot;
use smcbench_sim::{ControllerKind, ValidScenario};

fn comparison() -> &'static Comparison {
    static C: OnceLock<Comparison> = OnceLock::new();
    C.get_or_init(|| {
        let mut s = ValidScenario::paper_default().into_inner();
        s.duration = 0.1;
        s.metrics.steady_from = 0.05;
        compare(
            &s.validate().unwrap(),
            &[ControllerKind::Tsm.into(), ControllerKind::EsSosmc.into()],
            &CompareOptions {
                robustness: false,
                ..Default::default()
            },
        )
        .unwrap()
    })
}

/// The hostile names: each C0 control, DEL, U+0085, U+009B, U+FFFF, each between markup
/// breakers.
fn hostile_names() -> Vec<String> {
    let mut specials: Vec<char> = (0u32..0x20).filter_map(char::from_u32).collect();
    specials.extend(['\u{7f}', '\u{85}', '\u{9b}', '\u{ffff}']);
    let mut names: Vec<String> = specials
        .iter()
        .map(|c| format!("x{c}[31mRED<!--<script>]]>&\"'{c}"))
        .collect();
    names.push("x\u{1b}[31mRED\u{7}".into());
    names.push("<!--<script>alert(1)</script>".into());
    names.push("]]><![CDATA[&amp;\"'".into());
    names
}

/// The text an XML parser reads back for `s` written through the stand-ins.
fn read_back(s: &str) -> String {
    visible(s).into_owned()
}

/// The five compare figures as SVG, drawn as `compare_figures` draws them (without the PNGs,
/// which the report test renders).
fn compare_svgs(c: &Comparison) -> Vec<(&'static str, String)> {
    let s = &c.summary.scenario;
    let seed = c.summary.seed;
    let views = RunView::all(c);
    let surface = s.parts().surface().unwrap();
    vec![
        ("position", figures::position(s, &views, seed, true)),
        ("energy", figures::energy(s, &views, seed)),
        ("control", figures::control(s, &views, seed)),
        ("phase", figures::phase(s, &views, seed, surface)),
        ("noise", figures::noise(s, &views, seed)),
    ]
    .into_iter()
    .map(|(n, f)| (n, plot::svg(&f).unwrap()))
    .collect()
}

fn texts(doc: &roxmltree::Document) -> Vec<String> {
    doc.descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| n.descendants().filter_map(|t| t.text()).collect())
        .collect()
}

#[test]
fn every_compare_figure_is_well_formed_xml_for_every_hostile_scenario_name() {
    let base = comparison();
    for name in hostile_names() {
        let mut c = base.clone();
        c.summary.scenario.name = name.clone();
        for (fig, svg) in compare_svgs(&c) {
            let doc = roxmltree::Document::parse(&svg)
                .unwrap_or_else(|e| panic!("{fig} for name {name:?}: not XML: {e}"));
            if fig != "control" && fig != "phase" {
                // the figures whose title names the scenario carry its text
                let want = read_back(&name);
                assert!(
                    texts(&doc).iter().any(|t| t.contains(&want)),
                    "{fig}: {want:?} not among {:?}",
                    texts(&doc)
                );
            }
            assert!(
                !svg.chars().any(|c| replacement(c).is_some()),
                "{fig}: a raw control in the SVG for {name:?}"
            );
        }
    }
}

#[test]
fn the_report_page_carries_hostile_names_only_escaped() {
    let mut c = comparison().clone();
    let name = "x\u{1b}[31mRED\u{7}<!--<script>alert(1)</script>]]>&\"'\u{0}\u{85}";
    c.summary.scenario.name = name.into();
    let dir = tempfile::tempdir().unwrap();
    // the real path: compare_figures (SVG and PNG) and the page, written
    smcbench_report::write_compare(dir.path(), &c).unwrap();
    let page = std::fs::read_to_string(dir.path().join("report.html")).unwrap();
    assert!(
        !page.chars().any(|c| replacement(c).is_some()),
        "a raw control in report.html"
    );
    assert!(!page.contains("<!--<script>") && !page.contains("<script"));
    assert!(page.contains(&format!(
        "<title>smcbench report: {}</title>",
        smcbench_report::html::esc(name)
    )));
    // every inlined figure is well-formed XML
    let mut rest = page.as_str();
    let mut n = 0;
    while let Some(i) = rest.find("<svg") {
        let end = rest[i..].find("</svg>").expect("an unclosed <svg>") + i + "</svg>".len();
        roxmltree::Document::parse(&rest[i..end]).unwrap_or_else(|e| panic!("inline svg {n}: {e}"));
        rest = &rest[end..];
        n += 1;
    }
    assert_eq!(n, 5, "the five figures are inlined");
    for f in ["position", "energy", "control", "phase", "noise"] {
        let svg = std::fs::read_to_string(dir.path().join(format!("{f}.svg"))).unwrap();
        roxmltree::Document::parse(&svg).unwrap_or_else(|e| panic!("{f}.svg: {e}"));
    }
}

/// A user plant's name is user text too: the report names it only escaped.
#[test]
fn the_report_names_a_hostile_user_plant_only_escaped() {
    let mut c = comparison().clone();
    let name = "stage\u{1b}[31m<!--<script>alert(1)</script>]]>&\"'\u{0}";
    c.summary.custom_plant = Some(name.into());
    let dir = tempfile::tempdir().unwrap();
    smcbench_report::write_compare(dir.path(), &c).unwrap();
    let page = std::fs::read_to_string(dir.path().join("report.html")).unwrap();
    assert!(!page.chars().any(|c| replacement(c).is_some()));
    assert!(!page.contains("<!--<script>") && !page.contains("<script"));
    assert!(page.contains(&format!(
        " · user plant <b>{}</b>",
        smcbench_report::html::esc(name)
    )));
}
