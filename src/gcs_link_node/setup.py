from setuptools import find_packages, setup

package_name = 'gcs_link_node'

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
    description='MAVLink 2 ground-station link: telemetry, mission protocol, commands, signing.',
    license='Apache-2.0',
    entry_points={'console_scripts': [
            'gcs_link_node = gcs_link_node.node:main'
    ]},
)
