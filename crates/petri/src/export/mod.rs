//! Exports of nets for other tools: versioned JSON, PNML, Graphviz DOT, Promela for spin.
