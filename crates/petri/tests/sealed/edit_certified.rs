// The net inside a certified net cannot be edited: it is reachable only as `&Net`, and
// `Net`'s mutators are private to the petri crate.
use petri::{LocalName, OriginId};

fn edit(certified: &mut petri::CertifiedNet) {
    let _ = certified.net.add_place(OriginId(0), LocalName::new("extra"));
    let _ = certified.net().add_rest_token(petri::PlaceId(0));
}

fn main() {
    let mut net = petri::Net::new();
    let _ = net.add_place(OriginId(0), LocalName::new("extra"));
    let _ = edit;
}
