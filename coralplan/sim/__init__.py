"""MuJoCo pool simulation and the coral asset library it shares with the data stage."""
