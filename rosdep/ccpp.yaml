# rosdep keys that ccpp needs and ros/rosdistro does not resolve on Ubuntu noble (ROS 2 Jazzy):
# each installs from PyPI. Checked against rosdistro's rosdep/python.yaml on 2026-12-15
# (docs/dependencies.md lists every key of every package.xml and where it comes from).
# Use:  echo "yaml file://$PWD/rosdep/ccpp.yaml" | sudo tee /etc/ros/rosdep/sources.list.d/50-ccpp.list
#       rosdep update && rosdep install --from-paths ros2_ws/src --ignore-src -y
python3-torch-pip:  # rosdistro's python3-pytorch-pip is end-of-life
  debian:
    pip:
      packages: [torch]
  ubuntu:
    pip:
      packages: [torch]
python3-numba-pip:  # rosdistro's python3-numba covers Ubuntu bionic and focal only
  debian:
    pip:
      packages: [numba]
  ubuntu:
    pip:
      packages: [numba]
python3-rosbags-pip:
  debian:
    pip:
      packages: [rosbags]
  ubuntu:
    pip:
      packages: [rosbags]
python3-gymnasium-pip:
  debian:
    pip:
      packages: [gymnasium]
  ubuntu:
    pip:
      packages: [gymnasium]
python3-tensorboard-pip:  # rosdistro has only tensorboardX
  debian:
    pip:
      packages: [tensorboard]
  ubuntu:
    pip:
      packages: [tensorboard]
python3-elkai-pip:
  debian:
    pip:
      packages: [elkai]
  ubuntu:
    pip:
      packages: [elkai]
python3-threadpoolctl-pip:  # rosdistro has no threadpoolctl key
  debian:
    pip:
      packages: [threadpoolctl]
  ubuntu:
    pip:
      packages: [threadpoolctl]
python3-ray-pip:
  debian:
    pip:
      packages: [ray]
  ubuntu:
    pip:
      packages: [ray]
python3-playwright-pip:
  debian:
    pip:
      packages: [playwright]
  ubuntu:
    pip:
      packages: [playwright]
python3-mcap-pip:
  debian:
    pip:
      packages: [mcap]
  ubuntu:
    pip:
      packages: [mcap]
