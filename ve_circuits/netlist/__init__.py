"""Netlists: the parser, expressions, the element table, topology checks and output names."""
