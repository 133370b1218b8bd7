from setuptools import find_packages, setup

package_name = 'takeoff_landing_node'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='Autoflight developers',
    maintainer_email='autoflight@example.org',
    description='Automatic takeoff and landing: runway geometry, takeoff/landing trajectory on '
                'the traj_gen interface, phase machine with automatic go-around, ground-roll law.',
    license='Apache-2.0',
    entry_points={'console_scripts': [
            'takeoff_landing_node = takeoff_landing_node.node:main'
    ]},
)
