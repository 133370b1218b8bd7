from setuptools import find_packages, setup

package_name = 'autoflight_common'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={package_name: ['data/*.xml']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='Autoflight developers',
    maintainer_email='autoflight@example.org',
    description='Shared frames, units, atmosphere and ROS helpers for autoflight',
    license='Apache-2.0',
    entry_points={'console_scripts': []},
)
