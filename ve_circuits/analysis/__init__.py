"""Analysis: state space, exact transfer functions, hand-model comparison and their renderings."""
