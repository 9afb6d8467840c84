// A net edited by hand (the test-support path) is a plain net: it does not become a
// certified one, and the player takes only certified nets.
fn main() {
    let raw = petri::raw::RawNet::new();
    let _player = petri::player::Player::new(&*raw);
    let _certified: petri::CertifiedNet = raw.into_net();
}
