fn main() {
    let _m = mcl_macros::mission!(file = "../../../../missions/paper/fig5_as_printed.mcl");
}
