# Pipeline centre line extracted from one camera frame (paper section IV.C.1).
# header.stamp and header.frame_id are those of the source image.
std_msgs/Header header

# False when no line family was found (no pipe in view); the other fields are then 0.
bool detected

# Hough normal form of the centre line in image pixel coordinates, origin at the
# top-left pixel corner, x to the right, y down: x cos(theta) + y sin(theta) = rho.
# [px]
float64 rho
# Angle of the line normal from the image x axis, folded into [0, pi). [rad]
float64 theta

# Perpendicular distance from the image centre to the centre line (d_c). [px]
float64 distance_to_center

# Number of Hough lines in the modal angle bin that defined the centre line.
uint32 num_lines
