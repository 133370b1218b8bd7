# rosdep keys of this workspace's Python dependencies that rosdistro's rosdep/python.yaml does
# not define (the others, python3-numpy, ..., are rosdistro's). To use them with rosdep:
#   echo "yaml file://$PWD/rosdep.yaml" | sudo tee /etc/ros/rosdep/sources.list.d/50-autoflight.list
#   rosdep update && rosdep install --from-paths src --ignore-src
# (make build installs everything from requirements.txt with pip instead; tests/test_manifests.py
# checks that the package.xml files declare what the code imports under these keys)
python3-jsbsim-pip:
  debian:
    pip:
      packages: [jsbsim]
  ubuntu:
    pip:
      packages: [jsbsim]
python3-mcap-pip:
  debian:
    pip:
      packages: [mcap]
  ubuntu:
    pip:
      packages: [mcap]
python3-dask-pip:
  debian:
    pip:
      packages: [dask]
  ubuntu:
    pip:
      packages: [dask]
python3-distributed-pip:
  debian:
    pip:
      packages: [distributed]
  ubuntu:
    pip:
      packages: [distributed]
python3-pyarrow-pip:
  debian:
    pip:
      packages: [pyarrow]
  ubuntu:
    pip:
      packages: [pyarrow]
python3-pymavlink-pip:
  debian:
    pip:
      packages: [pymavlink]
  ubuntu:
    pip:
      packages: [pymavlink]
