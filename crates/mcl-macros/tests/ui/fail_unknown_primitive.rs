fn main() {
    let _m = mcl_macros::mission!("mission { Goto(1, 2); Surfce() }");
}
