fn main() {
    let _m = mcl_macros::mission!("mission { while (True()) { Lights(ON) } }");
}
