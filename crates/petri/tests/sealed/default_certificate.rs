// There is no default, empty-handed "proved" certificate.
fn main() {
    let _proved = petri::Certificate::default();
}
