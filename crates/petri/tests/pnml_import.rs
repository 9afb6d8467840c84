//! The PNML importer reads what the Model Checking Contest publishes and refuses, with where
//! and why, what it cannot read correctly (issue #18, item 5): a document that is not PNML or
//! is cut short, a net that is not P/T, duplicate ids and arcs, source transitions, markings
//! that are not numbers; CDATA labels and reference nodes on other pages are read.

use petri::export::{from_pnml, pnml::PnmlError};
use petri::{PlaceId, TransitionId};

/// A mutual exclusion in the form the Model Checking Contest publishes: namespace, 2009 P/T
/// net type, two pages (the second reaches the first's places through reference nodes),
/// `<text>` labels, a tool-specific element to ignore.
const MUTEX: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<pnml xmlns="http://www.pnml.org/version-2009/grammar/pnml">
  <net id="mutex" type="http://www.pnml.org/version-2009/grammar/ptnet">
    <name><text>mutex</text></name>
    <page id="main">
      <place id="idle1"><name><text>idle1</text></name><initialMarking><text>1</text></initialMarking></place>
      <place id="busy1"><name><text>busy1</text></name></place>
      <place id="lock"><initialMarking><text>1</text></initialMarking></place>
      <transition id="enter1"/>
      <transition id="leave1"/>
      <arc id="a1" source="idle1" target="enter1"><inscription><text>1</text></inscription></arc>
      <arc id="a2" source="lock" target="enter1"/>
      <arc id="a3" source="enter1" target="busy1"/>
      <arc id="a4" source="busy1" target="leave1"/>
      <arc id="a5" source="leave1" target="idle1"/>
      <arc id="a6" source="leave1" target="lock"/>
      <toolspecific tool="x" version="1"><place id="ignored"/></toolspecific>
    </page>
    <page id="second">
      <referencePlace id="lockref" ref="lock"/>
      <place id="idle2"><initialMarking><text><![CDATA[1]]></text></initialMarking></place>
      <place id="busy2"/>
      <transition id="enter2"/>
      <transition id="leave2"/>
      <arc id="b1" source="idle2" target="enter2"/>
      <arc id="b2" source="lockref" target="enter2"/>
      <arc id="b3" source="enter2" target="busy2"/>
      <arc id="b4" source="busy2" target="leave2"/>
      <arc id="b5" source="leave2" target="idle2"/>
      <arc id="b6" source="leave2" target="lockref"/>
    </page>
  </net>
</pnml>"#;

fn error(doc: &str) -> String {
    from_pnml(doc).expect_err("refused").to_string()
}

#[test]
fn the_contest_form_is_read_with_pages_references_and_cdata() {
    let n = from_pnml(MUTEX).expect("reads");
    assert_eq!(n.net.place_count(), 5);
    assert_eq!(n.net.transition_count(), 4);
    assert_eq!(n.place_ids, ["idle1", "busy1", "lock", "idle2", "busy2"]);
    // The CDATA marking of idle2 counts; the tool-specific place does not exist.
    let marked: Vec<&str> = (0..5)
        .filter(|&p| n.initial.contains(PlaceId(p)))
        .map(|p| n.place_ids[p as usize].as_str())
        .collect();
    assert_eq!(marked, ["idle1", "lock", "idle2"]);
    // enter2 takes the lock through the reference on the second page.
    let enter2 = n
        .transition_ids
        .iter()
        .position(|t| t == "enter2")
        .expect("enter2");
    let pre = n.net.pre(TransitionId(enter2 as u32));
    assert!(
        pre.contains(&PlaceId(2)) && pre.contains(&PlaceId(3)),
        "{pre:?}"
    );
}

#[test]
fn a_document_that_is_not_pnml_is_refused() {
    for doc in [
        "",
        "   \n\t ",
        "hello, world",
        "<foo/>",
        "<?xml version=\"1.0\"?>",
    ] {
        assert!(
            matches!(
                from_pnml(doc),
                Err(PnmlError::Structure(_) | PnmlError::Xml { .. })
            ),
            "{doc:?} was accepted"
        );
    }
    assert!(error("").contains("no <pnml> element"));
    assert!(error("<foo/>").contains("not <pnml>"));
    assert!(error("<pnml></pnml>").contains("no <net>"));
}

#[test]
fn every_cut_of_a_document_is_refused() {
    // Cut anywhere before its end, including between two elements (the old importer took a
    // mutex cut halfway through its arcs as a net with other states and deadlocks).
    let end = MUTEX.trim_end().len();
    for cut in (0..end).filter(|c| MUTEX.is_char_boundary(*c)) {
        assert!(
            from_pnml(&MUTEX[..cut]).is_err(),
            "the document cut at byte {cut} of {end} was accepted"
        );
    }
    assert!(error(&MUTEX[..MUTEX.find("<arc id=\"a4\"").expect("a4")]).contains("cut short"));
}

#[test]
fn what_is_not_a_one_safe_ordinary_pt_net_is_refused_with_why() {
    let symmetric = MUTEX.replace("grammar/ptnet", "grammar/symmetricnet");
    assert!(error(&symmetric).contains("is not a P/T net"));
    let two_nets = MUTEX.replace("</net>\n</pnml>", "</net><net id=\"b\"/>\n</pnml>");
    assert!(error(&two_nets).contains("more than one <net>"));
    let duplicate_id = MUTEX.replace("<place id=\"busy2\"/>", "<place id=\"busy1\"/>");
    assert!(error(&duplicate_id).contains("id `busy1` is used twice"));
    let duplicate_arc = MUTEX.replace(
        "<arc id=\"b6\" source=\"leave2\" target=\"lockref\"/>",
        "<arc id=\"b6\" source=\"leave2\" target=\"lock\"/><arc id=\"b7\" source=\"leave2\" target=\"lockref\"/>",
    );
    assert!(
        error(&duplicate_arc).contains("arcs `b6` and `b7` both join `leave2` to `lock`"),
        "{}",
        error(&duplicate_arc)
    );
    let weight = MUTEX.replace("<inscription><text>1</text>", "<inscription><text>2</text>");
    assert!(error(&weight).contains("weight 2"));
    let nan = MUTEX.replace(
        "<inscription><text>1</text>",
        "<inscription><text>one</text>",
    );
    assert!(error(&nan).contains("`one`, not a number"));
    let marking = MUTEX.replace("<text><![CDATA[1]]></text>", "<text>2</text>");
    assert!(error(&marking).contains("initial marking 2"));
    // A transition with no input place would be enabled in every marking.
    let source = MUTEX
        .replace("<arc id=\"b1\" source=\"idle2\" target=\"enter2\"/>", "")
        .replace("<arc id=\"b2\" source=\"lockref\" target=\"enter2\"/>", "");
    assert!(error(&source).contains("transition `enter2` has no input place"));
    let place_to_place = MUTEX.replace(
        "<arc id=\"b3\" source=\"enter2\" target=\"busy2\"/>",
        "<arc id=\"b3\" source=\"idle2\" target=\"busy2\"/>",
    );
    assert!(error(&place_to_place).contains("an arc joins a place and a transition"));
    let dangling_ref = MUTEX.replace("ref=\"lock\"", "ref=\"nowhere\"");
    assert!(error(&dangling_ref).contains("unknown node `nowhere`"));
    let looping_ref = MUTEX.replace(
        "<referencePlace id=\"lockref\" ref=\"lock\"/>",
        "<referencePlace id=\"lockref\" ref=\"r2\"/><referencePlace id=\"r2\" ref=\"lockref\"/>",
    );
    assert!(error(&looping_ref).contains("refers to itself"));
    let no_id = MUTEX.replace("<place id=\"busy2\"/>", "<place/>");
    assert!(error(&no_id).contains("has no id"));
}
