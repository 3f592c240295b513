"""Launch files, the graph declaration and configuration of the TVC platform's node graph."""
