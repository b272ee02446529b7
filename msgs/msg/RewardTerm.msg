# One named term of a shaped reward (paper eq. 5-7), e.g. "alive", "velocity",
# "arrival", "impatience", "collision", "heading", "centre_offset".
string name
float64 value
