# From COLA2 (IQUA Robotics, CIRS Girona) cola2_msgs/msg/NED.msg: fields and comments as
# rosidl generated them for the ROS 2 port (ned__struct.h in
# github.com/mazenelgabalawy/mini_girona); the .msg itself is not in the stored sources.
# Position or velocity in the right-handed NED coordinate frame.

# metres north, positive towards true north.
float64 north

# metres east, positive towards true east.
float64 east

# metres down, positive towards the centre of the earth.
float64 depth
