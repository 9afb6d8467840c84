fn main() {
    let m: mcl::Embedded = mcl_macros::mission!(file = "../../../../missions/object_recovery.mcl");
    let (net, root) = m.net().expect("embedded net reads back");
    assert!(m.unbound.contains(&"OBJECT_X"));
    let r = petri::instant_facts(&net, &root);
    assert!(!r.instant_ok);
    let inline = mcl_macros::mission!("mission { Goto(1, 2); Surface() }");
    let (net, root) = inline.net().expect("reads back");
    let report = petri::verify(&net, &root, &petri::VerifyOptions::default());
    assert!(report.is_proved());
    assert_eq!(inline.tasks, 2);
}
