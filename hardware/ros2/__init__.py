"""The robot's ROS 2 stack as a backend: ROS 2 messages on rosbags' type store, carried by zenoh (through
``zenoh-bridge-ros2dds``) or DDS; the ``ros2`` extra (``pip install 'roverbt[ros2]'``)."""
