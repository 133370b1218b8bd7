from setuptools import find_packages, setup

package_name = 'autoflight_design'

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
    description='Design tools: inner-loop gain schedule and autothrust gains from the plant '
                'linearization, and their linear closed-loop checks.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'design_inner_loop = autoflight_design.inner_loop:ros_main',
        ],
        # `autoflight design-inner-loop` (autoflight_bringup.cli.PLUGIN_GROUP)
        'autoflight.commands': [
            'design-inner-loop = autoflight_design.inner_loop:main',
        ],
    },
)
