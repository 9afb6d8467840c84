// A certified net cannot be assembled by hand: its fields are private, even when every part
// is taken from a real certified net.
fn forge(real: &petri::CertifiedNet, other: petri::Net) -> petri::CertifiedNet {
    petri::CertifiedNet {
        net: other,
        interface: real.interface(),
        certificate: real.certificate().clone(),
        facts: real.facts(),
    }
}

fn main() {
    let _ = forge;
}
