fn main() {
    let _m = mcl_macros::mission!("mission { Surface() }", catalogue = "x.toml");
}
